#!/usr/bin/env bash
# tests/support/netns.sh up|down PREFIX N: N "hosts" as network namespaces PREFIX-h1..hN, each
# with a veth (PREFIX-vK, address 10.<net>.0.K/24) whose peer sits on a bridge inside a switch
# namespace PREFIX-sw; nothing is added to the root namespace. `down` removes them all (and is
# safe to run twice). Needs root and iproute2.
set -euo pipefail
cmd=${1:?up|down}; prefix=${2:?prefix}; n=${3:-2}; net=${4:-77}
ip=/usr/sbin/ip
[ -x $ip ] || ip=$(command -v ip)
down() {
  for k in $(seq 1 "$n"); do $ip netns del "$prefix-h$k" 2>/dev/null || true; done
  $ip netns del "$prefix-sw" 2>/dev/null || true
}
if [ "$cmd" = down ]; then down; exit 0; fi
trap 'down' ERR
$ip netns add "$prefix-sw"
$ip -n "$prefix-sw" link add br0 type bridge
$ip -n "$prefix-sw" link set br0 up
for k in $(seq 1 "$n"); do
  h="$prefix-h$k"
  $ip netns add "$h"
  # Created inside the switch namespace, one end moved to the host: never in the root namespace.
  $ip -n "$prefix-sw" link add "s$k" type veth peer name "v$k"
  $ip -n "$prefix-sw" link set "v$k" netns "$h"
  $ip -n "$prefix-sw" link set "s$k" master br0
  $ip -n "$prefix-sw" link set "s$k" up
  $ip -n "$h" link set lo up
  $ip -n "$h" link set "v$k" up
  $ip -n "$h" addr add "10.$net.0.$k/24" dev "v$k"
  $ip -n "$h" route add 224.0.0.0/4 dev "v$k"   # multicast discovery leaves on the veth
done
