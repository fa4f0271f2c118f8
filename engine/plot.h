// Learning-curve pictures (PNG) drawn by gnuplot from the runs' metrics.csv.
#pragma once

#include <string>
#include <vector>

namespace bsac::engine {

struct PlotSeries {
  std::string label;               // legend entry
  std::vector<std::string> runs;   // run folders; several = seeds, drawn as mean and a band
};

// One run: evaluation return against env steps, training returns as dots behind.
// Writes `png`; throws std::runtime_error (with what to install) when gnuplot fails.
void PlotRun(const std::string& run_dir, const std::string& title, const std::string& png);

// Several series on one picture; a series of several runs is drawn as the mean of their
// evaluation returns at the steps all of them reached, with a band of one standard deviation.
void PlotSeriesPng(const std::vector<PlotSeries>& series, const std::string& title,
                   const std::string& png);

// A curve with a band around it (mean and an interval), for `bsac report`; or, with `points`,
// published figures at a few x (mean only), drawn as marks joined by a dashed line.
struct Band {
  std::string label;
  std::vector<double> x, mean, lo, hi;
  bool points = false;
};
// Several bands on one picture; writes `png`.
void PlotBands(const std::vector<Band>& bands, const std::string& title, const std::string& xlabel,
               const std::string& png);

// Groups run folders into series: runs whose settings differ only in the seed (ResultIdentity),
// labelled by task and algorithm, and by folder name where two series would share a label.
std::vector<PlotSeries> GroupRuns(const std::vector<std::string>& runs);

}  // namespace bsac::engine
