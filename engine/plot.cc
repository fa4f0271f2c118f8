#include "engine/plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "algo/registry.h"
#include "engine/config.h"
#include "engine/metrics.h"
#include "engine/report.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

// Runs gnuplot on `script` (written next to the picture, then removed).
void RunGnuplot(const std::string& script, const std::string& png) {
  const fs::path dir = fs::path(png).parent_path().empty() ? fs::path(".") : fs::path(png).parent_path();
  const fs::path file = dir / (fs::path(png).filename().string() + ".gp");
  std::ofstream(file) << script;
  const std::string command = "gnuplot " + Quote(file.string()) + " 2>" + Quote(file.string() + ".err");
  const int rc = std::system(command.c_str());
  std::string err;
  if (rc != 0) {
    std::ifstream in(file.string() + ".err");
    std::stringstream s;
    s << in.rdbuf();
    err = s.str();
  }
  fs::remove(file);
  fs::remove(file.string() + ".err");
  if (rc != 0) {
    throw std::runtime_error("gnuplot failed drawing " + png +
                             (err.empty() ? std::string(" (is it installed? apt-get install gnuplot-nox)")
                                          : ": " + err));
  }
}

std::string Header(const std::string& title, const std::string& png,
                   const std::string& xlabel = "environment steps") {
  return fmt::format(
      "set terminal pngcairo size 1000,620 enhanced font 'Sans,11'\nset output {}\n"
      "set title {} noenhanced\nset xlabel {}\nset ylabel 'return'\n"
      "set grid\nset key left top\nset datafile separator ','\n",
      Quote(png), Quote(title), Quote(xlabel));
}

constexpr const char* kColors[] = {"#c0392b", "#2471a3", "#229954", "#7d3c98", "#d68910",
                                   "#566573", "#17a589", "#a04000"};

}  // namespace

void PlotRun(const std::string& run_dir, const std::string& title, const std::string& png) {
  Curve eval, train;
  ReadMetrics((fs::path(run_dir) / "metrics.csv").string(), &eval, &train);
  const fs::path data = fs::path(png).string() + ".data";
  {
    std::ofstream out(data);
    for (size_t i = 0; i < train.step.size(); ++i) out << "t," << train.step[i] << ',' << train.value[i] << '\n';
    for (size_t i = 0; i < eval.step.size(); ++i) out << "e," << eval.step[i] << ',' << eval.value[i] << '\n';
  }
  std::string script = Header(title, png);
  script += fmt::format(
      "plot {0} using 2:(strcol(1) eq 't' ? $3 : NaN) with points pt 7 ps 0.3 lc rgb '#b0c4de' "
      "title 'training episodes', \\\n     {0} using 2:(strcol(1) eq 'e' ? $3 : NaN) with "
      "linespoints lw 2 pt 7 ps 0.6 lc rgb '#c0392b' title 'evaluation (deterministic, mean)'\n",
      Quote(data.string()));
  if (eval.step.empty() && train.step.empty()) {
    script = Header(title, png) + "set label 1 'no episodes yet' at graph 0.4, graph 0.5\nplot [0:1][0:1] NaN notitle\n";
  }
  try {
    RunGnuplot(script, png);
  } catch (...) {
    fs::remove(data);
    throw;
  }
  fs::remove(data);
}

void PlotSeriesPng(const std::vector<PlotSeries>& series, const std::string& title,
                   const std::string& png) {
  std::string plots;
  std::vector<fs::path> files;
  for (size_t s = 0; s < series.size(); ++s) {
    // Mean and std at each step every run reached.
    std::map<double, std::vector<double>> at;
    for (const auto& run : series[s].runs) {
      Curve eval, train;
      ReadMetrics((fs::path(run) / "metrics.csv").string(), &eval, &train);
      for (size_t i = 0; i < eval.step.size(); ++i) at[eval.step[i]].push_back(eval.value[i]);
    }
    const fs::path data = fs::path(png).string() + ".series" + std::to_string(s);
    files.push_back(data);
    std::ofstream out(data);
    for (const auto& [step, values] : at) {
      if (values.size() != series[s].runs.size()) continue;
      double mean = 0, var = 0;
      for (double v : values) mean += v;
      mean /= values.size();
      for (double v : values) var += (v - mean) * (v - mean);
      const double sd = values.size() > 1 ? std::sqrt(var / (values.size() - 1)) : 0.0;
      out << step << ',' << mean << ',' << mean - sd << ',' << mean + sd << '\n';
    }
    const char* color = kColors[s % 6];
    const std::string label = series[s].label + (series[s].runs.size() > 1
                                                     ? fmt::format(" ({} runs, mean +- std)", series[s].runs.size())
                                                     : std::string());
    plots += fmt::format("{}{} using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '{}' notitle, "
                         "{} using 1:2 with lines lw 2 lc rgb '{}' title {} noenhanced",
                         plots.empty() ? "" : ", \\\n     ", Quote(data.string()), color,
                         Quote(data.string()), color, Quote(label));
  }
  std::string script = Header(title, png) + "plot " + plots + "\n";
  try {
    RunGnuplot(script, png);
  } catch (...) {
    for (const auto& f : files) fs::remove(f);
    throw;
  }
  for (const auto& f : files) fs::remove(f);
}

void PlotBands(const std::vector<Band>& bands, const std::string& title, const std::string& xlabel,
               const std::string& png) {
  std::string plots;
  std::vector<fs::path> files;
  for (size_t b = 0; b < bands.size(); ++b) {
    const fs::path data = fs::path(png).string() + ".band" + std::to_string(b);
    files.push_back(data);
    std::ofstream out(data);
    const Band& band = bands[b];
    for (size_t i = 0; i < band.x.size(); ++i) {
      out << band.x[i] << ',' << band.mean[i] << ',' << band.lo[i] << ',' << band.hi[i] << '\n';
    }
    const char* color = kColors[b % 8];
    const std::string sep = plots.empty() ? "" : ", \\\n     ";
    if (band.points) {
      plots += fmt::format("{}{} using 1:2 with linespoints dt 2 pt 7 ps 1.2 lw 1.5 lc rgb '{}' "
                           "title {} noenhanced",
                           sep, Quote(data.string()), color, Quote(band.label));
      continue;
    }
    plots += fmt::format("{}{} using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc "
                         "rgb '{}' notitle, {} using 1:2 with lines lw 2 lc rgb '{}' title {} "
                         "noenhanced",
                         sep, Quote(data.string()), color, Quote(data.string()), color,
                         Quote(band.label));
  }
  std::string script = Header(title, png, xlabel);
  script += bands.empty() ? "set label 1 'no data' at graph 0.4, graph 0.5\nplot [0:1][0:1] NaN notitle\n"
                          : "plot " + plots + "\n";
  try {
    RunGnuplot(script, png);
  } catch (...) {
    for (const auto& f : files) fs::remove(f);
    throw;
  }
  for (const auto& f : files) fs::remove(f);
}

std::vector<PlotSeries> GroupRuns(const std::vector<std::string>& runs) {
  std::vector<PlotSeries> out;
  std::vector<std::string> identity;  // of each series
  for (const auto& run : runs) {
    RunConfig c;
    const fs::path config = fs::path(run) / "config.toml";
    std::ifstream in(config);
    if (!in) throw std::runtime_error("cannot read " + config.string() + ": is " + run + " a bsac run folder?");
    std::stringstream text;
    text << in.rdbuf();
    ApplyToml(text.str(), config.string(), c);
    const std::string id = ResultIdentity(c);
    const auto it = std::find(identity.begin(), identity.end(), id);
    if (it != identity.end()) {
      out[it - identity.begin()].runs.push_back(run);
      continue;
    }
    identity.push_back(id);
    out.push_back({c.env + " " + algo::FindAlgorithm(c.algo).label(c.learner()), {run}});
  }
  // Series of other settings under one label (paper and paper-alpha0.2 are both "SAC") are told
  // apart by their first run's folder name without the seed.
  std::map<std::string, int> uses;
  for (const auto& s : out) ++uses[s.label];
  for (auto& s : out) {
    if (uses[s.label] < 2) continue;
    fs::path folder = fs::path(s.runs[0]).lexically_normal();
    if (folder.filename().empty()) folder = folder.parent_path();
    s.label += " (" + WithoutSeed(folder.filename().string()) + ")";
  }
  return out;
}

}  // namespace bsac::engine
