// marc report FILE.mcap [--out DIR]: figures of a recorded run like the thesis's figs 6.9 and
// 6.12-6.25 (gnuplot PNGs: v and omega with their references; theta, X, Y with theirs; the XY
// path with the goal; the fault vector over time with the injected faults marked; the motor
// torques) and a summary table in Markdown and HTML. The series are joined by plant step from the
// recorded estimate, reference, ground truth, fault vectors and goal.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "cli.hpp"
#include "marc/bus/topics.hpp"
#include "marc/record/reader.hpp"
#include "marc/service/convert.hpp"
#include "marc/train/train.hpp"

namespace marc::cli {
namespace {

namespace fs = std::filesystem;

struct StepRow {
  std::optional<estimation::StateEstimate> est;
  std::optional<estimation::Reference> ref;
  std::optional<sensors::GroundTruth> truth;
};

template <class T>
bool decode(const record::MessageView& m, T& out) {
  return types::entry_of<T>().deserialize(reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size(), &out) &&
         types::validate(out);
}

struct ReportArgs {
  std::string file;
  std::string out;
  std::string gnuplot = "gnuplot";
};

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

int cmd_report(const ReportArgs& a) {
  record::McapReader r(a.file);
  const fs::path out =
      a.out.empty() ? fs::path(fs::path(a.file).replace_extension("").string() + "-report") : fs::path(a.out);
  fs::create_directories(out);
  std::map<std::uint64_t, StepRow> steps;
  std::vector<monitor::FaultVector> fvs;
  std::optional<mission::Goal> goal;
  std::uint64_t undecodable = 0;
  r.for_each_message([&](const record::MessageView& m) {
    if (m.channel == nullptr) return true;
    const std::string& topic = m.channel->topic;
    bool ok = true;
    if (topic == topics::kEstimate.name) {
      estimation::StateEstimate e;
      if ((ok = decode(m, e))) steps[e.stamp().step()].est = e;
    } else if (topic == topics::kReference.name) {
      estimation::Reference x;
      if ((ok = decode(m, x))) steps[x.stamp().step()].ref = x;
    } else if (topic == topics::kGroundTruth.name) {
      sensors::GroundTruth x;
      if ((ok = decode(m, x))) steps[x.stamp().step()].truth = x;
    } else if (topic == topics::kFaultVector.name) {
      monitor::FaultVector x;
      if ((ok = decode(m, x))) fvs.push_back(x);
    } else if (topic == topics::kGoal.name) {
      mission::Goal x;
      if ((ok = decode(m, x))) goal = x;
    }
    if (!ok) ++undecodable;
    return true;
  });
  if (steps.empty()) {
    throw bus::ConfigError("report: " + a.file +
                           " has no marc/estimation/state, reference or ground truth samples to plot");
  }

  // The series, one line per step with whatever was recorded for it (missing: empty cells).
  const fs::path csv = out / "series.csv";
  std::optional<double> reached_at;
  std::optional<std::uint64_t> reached_step;
  {
    std::ofstream f(csv);
    f << "t,x,y,theta,vx,omega,x_ref,y_ref,theta_ref,v_ref,omega_ref,tx,ty,ttheta,tvx,tomega,u1,u2,u3,u4,faults\n";
    auto cell = [&f](bool have, double v) {
      if (have) f << fmt("%.9g", v);
      f << ',';
    };
    for (const auto& [n, s] : steps) {
      const double t = s.truth ? s.truth->stamp().sim_time()
                       : s.est ? s.est->stamp().sim_time()
                               : s.ref->stamp().sim_time();
      f << fmt("%.4f", t) << ',';
      const bool e = s.est.has_value(), rf = s.ref.has_value(), tr = s.truth.has_value();
      cell(e, e ? s.est->x() : 0);
      cell(e, e ? s.est->y() : 0);
      cell(e, e ? s.est->theta() : 0);
      cell(e, e ? s.est->vx() : 0);
      cell(e, e ? s.est->omega() : 0);
      cell(rf, rf ? s.ref->x_ref() : 0);
      cell(rf, rf ? s.ref->y_ref() : 0);
      cell(rf, rf ? s.ref->theta_ref() : 0);
      cell(rf, rf ? s.ref->v_ref() : 0);
      cell(rf, rf ? s.ref->omega_ref() : 0);
      cell(tr, tr ? s.truth->x() : 0);
      cell(tr, tr ? s.truth->y() : 0);
      cell(tr, tr ? s.truth->theta() : 0);
      cell(tr, tr ? s.truth->vx() : 0);
      cell(tr, tr ? s.truth->omega() : 0);
      for (int k = 0; k < 4; ++k) cell(tr, tr ? s.truth->torque()[static_cast<std::size_t>(k)] : 0);
      f << (tr ? std::to_string(s.truth->active_faults()) : "") << '\n';
      if (rf && s.ref->goal_reached() && s.ref->phase() == estimation::LearnPhase::PHASE_MISSION && !reached_at) {
        reached_at = t;
        reached_step = n;
      }
    }
  }
  const fs::path fcsv = out / "fault_vector.csv";
  std::optional<double> first_alarm;
  std::string alarm_nets;
  {
    std::ofstream f(fcsv);
    f << "t,window,enc1,enc2,enc3,enc4,gps,ins,unc,enabled\n";
    for (const auto& v : fvs) {
      f << fmt("%.4f", v.stamp().sim_time()) << ',' << v.window();
      bool alarm = false;
      for (std::size_t k = 0; k < 7; ++k) {
        f << ',' << v.status()[k];
        if (v.status()[k] != 1) {
          alarm = true;
          if (!first_alarm) alarm_nets += (alarm_nets.empty() ? "" : "+") + service::network_name(k);
        }
      }
      if (alarm && !first_alarm) first_alarm = v.stamp().sim_time();
      f << ',' << (v.enabled() ? 1 : 0) << '\n';
    }
  }

  // gnuplot: one script, five figures.
  const fs::path gp = out / "report.gp";
  {
    std::ofstream g(gp);
    auto q = [](const fs::path& p) { return "'" + p.string() + "'"; };
    g << "# marc report: regenerate with `gnuplot " << gp.filename().string() << "`\n"
      << "set datafile separator ','\nset datafile missing ''\nset grid\nset key outside right\n"
      << "set terminal png size 1100,800\n";
    g << "set output " << q(out / "velocity.png")
      << "\nset multiplot layout 2,1 title 'velocities and references (thesis figs 6.12-6.13)'\n"
      << "set ylabel 'v [m/s]'\nplot " << q(csv)
      << " every ::1 using 1:5 with lines title 'v estimate', '' every ::1 using 1:10 with lines dt 2 title 'v_{ref}', "
         "'' every ::1 using 1:15 with lines title 'v truth'\n"
      << "set ylabel 'omega [rad/s]'\nset xlabel 't [s]'\nplot " << q(csv)
      << " every ::1 using 1:6 with lines title 'omega estimate', '' every ::1 using 1:11 with lines dt 2 title "
         "'omega_{ref}', '' every ::1 using 1:16 with lines title 'omega truth'\n"
      << "unset multiplot\nunset xlabel\n";
    g << "set output " << q(out / "pose.png")
      << "\nset multiplot layout 3,1 title 'pose and references (thesis figs 6.14-6.16)'\n"
      << "set ylabel 'theta [rad]'\nplot " << q(csv)
      << " every ::1 using 1:4 with lines title 'theta estimate', '' every ::1 using 1:9 with lines dt 2 title "
         "'theta_{ref}', '' every ::1 using 1:14 with lines title 'theta truth'\n"
      << "set ylabel 'X [m]'\nplot " << q(csv)
      << " every ::1 using 1:2 with lines title 'X estimate', '' every ::1 using 1:7 with lines dt 2 title 'X_{ref}', "
         "'' every ::1 using 1:12 with lines title 'X truth'\n"
      << "set ylabel 'Y [m]'\nset xlabel 't [s]'\nplot " << q(csv)
      << " every ::1 using 1:3 with lines title 'Y estimate', '' every ::1 using 1:8 with lines dt 2 title 'Y_{ref}', "
         "'' every ::1 using 1:13 with lines title 'Y truth'\n"
      << "unset multiplot\nunset xlabel\n";
    g << "set terminal png size 900,900\nset output " << q(out / "path.png")
      << "\nset size ratio -1\nset title 'XY path (thesis fig 6.9)'\n"
      << "set xlabel 'X [m]'\nset ylabel 'Y [m]'\nplot " << q(csv)
      << " every ::1 using 12:13 with lines title 'truth', '' every ::1 using 2:3 with lines title 'estimate', '' "
         "every ::1 using 7:8 with lines dt 2 title 'reference'";
    if (goal)
      g << ", '-' using 1:2 with points pt 7 ps 2 title 'goal'\n" << goal->x() << "," << goal->y() << "\ne\n";
    else
      g << "\n";
    g << "set size noratio\nunset title\nset terminal png size 1100,800\n";
    g << "set output " << q(out / "fault_vector.png")
      << "\nset title 'fault vector (1: default mode; thesis figs 6.17-6.25); shaded: a fault injected'\n"
      << "set xlabel 't [s]'\nset ylabel 'category (offset per network)'\nset yrange [0:24]\nset ytics ('enc1' 1, "
         "'enc2' 4, 'enc3' 7, 'enc4' 10, 'gps' 13, 'ins' 16, 'unc' 19)\n"
      << "plot " << q(csv)
      << " every ::1 using 1:($21 > 0 ? 23.5 : 1/0) with impulses lc rgb '#ffcccc' title 'fault active'";
    const char* names[] = {"enc1", "enc2", "enc3", "enc4", "gps", "ins", "unc"};
    for (int k = 0; k < 7; ++k) {
      g << ", " << q(fcsv) << " every ::1 using 1:($" << (3 + k) << " + " << 3 * k << " - 1) with steps lw 2 title '"
        << names[k] << "'";
    }
    g << "\nset yrange [*:*]\nset ytics autofreq\nunset title\n";
    g << "set output " << q(out / "torques.png") << "\nset title 'motor torques (applied)'\nset ylabel 'torque [N m]'\n"
      << "plot " << q(csv)
      << " every ::1 using 1:17 with lines title 'u1 RL', '' every ::1 using 1:18 with lines title 'u2 FL', '' every "
         "::1 using 1:19 with lines title 'u3 FR', '' every ::1 using 1:20 with lines title 'u4 RR'\n";
  }
  const fs::path exe = train::find_program(a.gnuplot);
  std::string plot_note;
  if (exe.empty()) {
    plot_note = "gnuplot ('" + a.gnuplot + "') not found: install gnuplot-nox; the CSV files and " + gp.string() +
                " were written";
  } else if (auto st = train::run_gnuplot(exe, gp, out / "gnuplot.log"); !st.ok) {
    plot_note = st.message;
  }

  // Summary.
  const auto& last = steps.rbegin()->second;
  double final_error = -1;
  if (goal && last.truth) final_error = std::hypot(last.truth->x() - goal->x(), last.truth->y() - goal->y());
  struct Row {
    std::string k, v;
  };
  std::vector<Row> rows{
      {"recording", a.file + (r.truncated() ? " (truncated: " + r.truncation()->reason + ")" : "")},
      {"steps", std::to_string(steps.begin()->first) + " .. " + std::to_string(steps.rbegin()->first)},
      {"goal", goal ? fmt("(%.2f, ", goal->x()) + fmt("%.2f) m", goal->y()) : "-"},
      {"time to goal",
       reached_at ? fmt("%.2f s", *reached_at) + " (step " + std::to_string(*reached_step) + ")" : "not reached"},
      {"final position error (truth)", final_error >= 0 ? fmt("%.3f m", final_error) : "-"},
      {"first alarm", first_alarm ? fmt("%.2f s", *first_alarm) + " (" + alarm_nets + ")" : "none"},
      {"fault-vector windows", std::to_string(fvs.size())},
      {"samples not decodable", std::to_string(undecodable)},
  };
  {
    std::ofstream md(out / "report.md");
    md << "# marc report: " << fs::path(a.file).filename().string() << "\n\n| | |\n|---|---|\n";
    for (const auto& row : rows) md << "| " << row.k << " | " << row.v << " |\n";
    md << "\n";
    for (const char* png : {"path", "velocity", "pose", "fault_vector", "torques"})
      md << "![" << png << "](" << png << ".png)\n";
    if (!plot_note.empty()) md << "\nFigures: " << plot_note << "\n";
  }
  {
    std::ofstream h(out / "report.html");
    h << "<!doctype html><meta charset=utf-8><title>marc report</title><h1>marc report: "
      << fs::path(a.file).filename().string() << "</h1><table border=1 cellpadding=4>";
    for (const auto& row : rows) h << "<tr><th align=left>" << row.k << "<td>" << row.v;
    h << "</table>";
    for (const char* png : {"path", "velocity", "pose", "fault_vector", "torques"}) {
      h << "<p><img src='" << png << ".png' alt='" << png << "'>";
    }
    if (!plot_note.empty()) h << "<p>Figures: " << plot_note;
  }
  for (const auto& row : rows) std::printf("%-30s %s\n", row.k.c_str(), row.v.c_str());
  std::printf("report: %s (report.md, report.html, %s)\n", out.c_str(),
              plot_note.empty() ? "5 PNG figures" : plot_note.c_str());
  return plot_note.empty() ? 0 : 1;
}

}  // namespace

void add_report_commands(CLI::App& app, int& exit_code) {
  auto ra = std::make_shared<ReportArgs>();
  auto* rep = app.add_subcommand("report", "figures (PNG) and a summary table (Markdown, HTML) of a recorded run");
  rep->add_option("FILE", ra->file, "MCAP file of `marc record`")->required();
  rep->add_option("--out", ra->out, "output directory (default: FILE without .mcap + -report)");
  rep->add_option("--gnuplot", ra->gnuplot, "gnuplot executable")->capture_default_str();
  rep->callback([ra, &exit_code] { exit_code = cmd_report(*ra); });
}

}  // namespace marc::cli
