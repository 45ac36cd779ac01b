// `marc launch SYSTEM --host NAME --emit-systemd DIR` (issue 21): the share of a system that runs
// on one host as systemd units, so a machine boots into it without a supervisor process.
//
//   marc-<system>-<process>.service  one per process of the host: the supervisor's command line
//                                    (Supervisor::command_of), its restart policy (respawn:,
//                                    backoff:, max_restarts:), SCHED_FIFO for rt_priority:
//   marc-<system>-mission.service    when the mission's host is this one: `marc goal X Y` once
//   marc-<system>.target             wants them all; `systemctl enable --now marc-<system>.target`
//
// Each unit's MARC_LAUNCH_ID is the boot id (%b): the processes of one boot are one launch (a
// planner restarted by systemd resumes its mode; after a reboot it starts a new mission).
#pragma once

#include <map>
#include <string>

#include "marc/launch/supervisor.hpp"

namespace marc::launch {

// File name -> contents, for the processes `sup` has (one host's: SupervisorOptions::host).
// `marc_bin`: the marc executable the mission unit runs.
std::map<std::string, std::string> systemd_units(const Supervisor& sup, const std::string& host,
                                                 const std::string& marc_bin);

// One ExecStart= word: quoted as systemd reads it (whitespace, quotes and backslashes inside
// double quotes; '%' and '$' doubled: systemd's specifiers and variables).
std::string systemd_word(const std::string& arg);

}  // namespace marc::launch
