#pragma once
// Shared set-up of the db tests: a scratch folder, a two-axis campaign, and the backends every
// contract test runs over (the file database and its in-memory twin).
#include "deflect/db/store.hpp"

#include <unistd.h>

#include <filesystem>
#include <random>
#include <string>

namespace deflect::db::test {

/// A fresh folder under the system temp dir, removed when the object dies.
struct ScratchDir {
  std::filesystem::path path;
  ScratchDir() {
    std::random_device rd;
    path = std::filesystem::temp_directory_path() /
           ("deflect-db-test-" + std::to_string(getpid()) + "-" + std::to_string(rd()));
    std::filesystem::create_directories(path);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  [[nodiscard]] std::string file(const std::string& name) const { return (path / name).string(); }
};

/// "memory" or "file": the contract suite runs over both.
inline Store open_backend(const std::string& backend, const ScratchDir& dir) {
  return backend == "memory" ? Store::open_memory() : Store::open(dir.file("campaign.sqlite"));
}

struct SmallCampaign {
  std::int64_t campaign_id = 0;
  std::int64_t phase_id = 0;
  std::int64_t scan_id = 0;
};

/// One campaign (axes Y_s0_Pa, porosity; target ΔV −1.972 ± 0.07 cm/s), one phase, one scan.
inline SmallCampaign make_small_campaign(Store& store, const std::string& name = "demo") {
  SmallCampaign c;
  CampaignRecord campaign;
  campaign.name = name;
  campaign.seed = 0xfedcba9876543210ULL;  // above 2^63: checks the signed storage round trip
  campaign.axis_names = {"Y_s0_Pa", "porosity"};
  campaign.config = {{"campaign", {{"name", name}}}};
  campaign.target_delta_v_m_s = -0.01972;
  campaign.target_tolerance_m_s = 0.0007;
  c.campaign_id = store.create_campaign(campaign);
  PhaseRecord phase;
  phase.campaign_id = c.campaign_id;
  phase.name = "strong intact rock";
  phase.planned_runs = 10;
  phase.planned_scans = 2;
  c.phase_id = store.add_phase(phase);
  ScanRecord scan;
  scan.campaign_id = c.campaign_id;
  scan.phase_id = c.phase_id;
  scan.index = 0;
  scan.seed = 42;
  scan.kind = "random";
  c.scan_id = store.add_scan(scan);
  return c;
}

inline RunRecord planned_run(const SmallCampaign& c, double y_s0_Pa, double porosity) {
  RunRecord r;
  r.campaign_id = c.campaign_id;
  r.scan_id = c.scan_id;
  r.parameters = {{"Y_s0_Pa", y_s0_Pa}, {"porosity", porosity}};
  return r;
}

}  // namespace deflect::db::test
