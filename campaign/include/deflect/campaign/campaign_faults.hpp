#pragma once
// Fault injection for the resume tests. With the environment variable
//   DEFLECT_CAMPAIGN_FAULT=<point>:<n>
// the campaign process kills itself (SIGKILL, as a power cut or the OOM killer would) the n-th time it
// passes <point>. Points: "plan" (a scan is computed, not yet stored), "planned" (stored), "spawn" (a
// job is started, not yet recorded), "submitted" (recorded), "ingest" (a result is read, not yet
// stored), "ingested" (stored). Without the variable this costs one string comparison per call.
namespace deflect::campaign {
void fault_point(const char* point);
}  // namespace deflect::campaign
