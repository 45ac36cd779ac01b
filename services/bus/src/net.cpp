#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>

#include <string>

#include "backends.hpp"

namespace marc::bus {

std::string interface_ipv4(const std::string& name) {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) throw ConfigError("getifaddrs failed while resolving interface " + name);
  std::string found, names;
  for (ifaddrs* i = list; i; i = i->ifa_next) {
    if (!i->ifa_addr || i->ifa_addr->sa_family != AF_INET) continue;
    char buf[INET_ADDRSTRLEN];
    inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(i->ifa_addr)->sin_addr, buf, sizeof buf);
    names += (names.empty() ? "" : ", ") + std::string(i->ifa_name) + " (" + buf + ")";
    if (name == i->ifa_name || name == buf) {
      found = buf;
      break;
    }
  }
  freeifaddrs(list);
  if (found.empty()) {
    throw ConfigError("network interface '" + name + "' has no IPv4 address here; interfaces: " + names +
                      " (set participant.interface in the QoS file or --iface)");
  }
  return found;
}

}  // namespace marc::bus
