// How much preview the feedforward needs: the max total error of feedforward_feedback_preview
// against its preview time Tp (log-spaced), on each scenario's manoeuvre and from three starts,
// beside the noncausal feedforward_feedback; the cost of one window's inversion; where the
// error curve bends (the knee) and from which Tp it stays within 10 % of the noncausal error.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/scenario/scenario.hpp"
#include "ctol/sweep/sweep.hpp"

namespace ctol {

struct PreviewStudySettings {
  std::vector<Scenario> scenarios;  // each: design model, plant, command, duration, integrator
  // Tp_i = min (max/min)^(i/(n-1)), ends included.
  std::size_t previews = 16;
  double preview_min_s = 0.05;
  double preview_max_s = 10.0;
  double interval_s = 0.02;  // the recompute interval, at most Tp / 2 (min(interval, Tp / 2))
  // The early start is the printed state on the command at t = -(preview_max + lead): the
  // closed loop flies the whole pre-actuation of every Tp.
  double lead_s = 1.0;
};

// The preview times, the interval and the lead checked: InputError unless 2-1000 preview times,
// kMinPreviewS <= preview_min_s < preview_max_s <= kMaxPreviewS, an interval from
// kMinPreviewIntervalS to kMaxPreviewS / 2 (preview_inversion.hpp) and a finite lead >= 0. The
// constructor checks them, then that every scenario is named once and that every case's windows
// are within kMaxPreviewWindows.
void check_preview_times(const PreviewStudySettings& settings);

// The starts of every case, in this order: "paper" (the printed state at t = 0), "exact" (that
// state with the pitch and pitch rate of the controller's theta* at t = 0), "early".
const std::vector<std::string>& preview_starts();
double preview_time_s(const PreviewStudySettings& settings, std::size_t i);

// Case index = s * (previews + 1) + i for scenario s: i < previews is Tp_i, i = previews the
// noncausal feedforward. A row: {"index", "scenario", "kind" (preview | noncausal), "preview_s"
// (null when noncausal), "recompute_interval_s", "windows", "max_picard_iterations",
// "design_cpu_s", "window_cpu_s" (design / windows; null when noncausal), "runs": {start:
// to_json(CaseOutcome)}}.
class PreviewStudy final : public SweepStudy {
 public:
  explicit PreviewStudy(PreviewStudySettings settings);
  std::string name() const override { return "preview"; }
  nlohmann::json settings() const override;
  std::size_t case_count() const override;
  nlohmann::json compute_row(std::size_t index) const override;
  std::string table_file() const override { return "preview.csv"; }
  std::string table(const std::vector<nlohmann::json>& rows) const override;
  // Per scenario and start: the noncausal error, the knee, the decay rate and the Tp within
  // 10 %; the cost of a window per Tp. On the excess error e(Tp) - e_noncausal where it is above
  // 1e-6 m (the integrator's floor is about 3e-8 m) and above e_noncausal: the knee is where its
  // log-log slope reaches -1 (Tp = 1/lambda for a pure exp(-lambda Tp)), the decay rate the
  // least-squares lambda. "First within 10 %" is the first Tp with e <= 1.1 e_noncausal, "within 10
  // %" the Tp from which on every grid point has it (both log-interpolated; null when none, or the
  // longest Tp, has it).
  nlohmann::json summary(const std::vector<nlohmann::json>& rows) const override;
  // The results table of docs/studies.md, from the summary.
  std::string markdown(const nlohmann::json& summary) const;

 private:
  PreviewStudySettings settings_;
};

}  // namespace ctol
