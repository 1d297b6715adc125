// A training run's directory (docs/training.md, "The run directory"): its paths, the writes both
// trainers make to it, the episodes.csv and events.jsonl formats, and on resume the logs cut back
// to what the checkpoint has seen (KeepLogRowsUpTo, KeepEventsUpTo), so a resumed run's logs
// continue exactly where its state does. The checkpoints inside it: train/checkpoint.hpp.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "coopnav/train/progress.hpp"
#include "core/json.hpp"

namespace coopnav::detail {

// Every path of a run directory and the writes both trainers make to it (docs/training.md, "The
// run directory"): config.json (the resolved config), episodes.csv (one row per episode, appended
// to), events.jsonl (one JSON object per line, appended to), policy.safetensors, LATEST and the
// checkpoint-<episode>/ directories below; the MASAC trainer's optional param_trace.csv.
class RunDirectory {
 public:
  explicit RunDirectory(std::string dir) : dir_(std::move(dir)) {}
  const std::string& dir() const { return dir_; }
  std::string config() const { return dir_ + "/config.json"; }
  std::string episodes() const { return dir_ + "/episodes.csv"; }
  std::string events() const { return dir_ + "/events.jsonl"; }
  std::string policy() const { return dir_ + "/policy.safetensors"; }
  std::string latest() const { return dir_ + "/LATEST"; }
  std::string param_trace() const { return dir_ + "/param_trace.csv"; }

  // Creates the directory (throws naming it if it cannot), writes config.json and, unless
  // episodes.csv exists (a resumed or continued run appends to it), the CSV header.
  void Create(const std::string& config_json, const std::string& csv_header) const;
  // One line appended to events.jsonl; one row (EpisodesCsvRow) appended to episodes.csv.
  void AppendEvent(const std::string& json_line) const;
  void AppendEpisode(const TrainEpisodeLog& log) const;
  // On resume: episodes.csv and events.jsonl cut back to what checkpoint `checkpoint_name` (at
  // `episode`, after `updates` updates) has seen (KeepLogRowsUpTo, KeepEventsUpTo below).
  void TrimLogs(const std::string& csv_header, const std::string& checkpoint_name, std::int64_t episode,
                std::int64_t updates) const;

 private:
  std::string dir_;
};

// episodes.csv (coopnav/train/progress.hpp): the header for an algorithm's own `columns`, and the
// row of one episode.
std::string EpisodesCsvHeader(const std::vector<LearnerColumn>& columns);
std::string EpisodesCsvRow(const TrainEpisodeLog& log);
// The "end" event of events.jsonl: the summary's counters, and its curriculum when it has one.
Json EndEventJson(const TrainRunSummary& summary);

// Rewrites the CSV log at `path` (atomically) to its header and the rows whose first column, an
// integer count (episode or update), is <= `limit`: the rows a cut-off run logged after the
// checkpoint it resumes from are dropped, so the log continues exactly where the state does. A
// kill can also leave a half-written last row: only complete rows (newline-terminated, with the
// header's column count) are kept.
void KeepLogRowsUpTo(const std::string& path, const std::string& header, std::int64_t limit);

// Rewrites events.jsonl (atomically) to the events a resumed checkpoint has seen: the complete
// JSON lines up to the "checkpoint" event of `checkpoint_name`. Without that event (a kill between
// writing LATEST and logging it), the lines whose "episode" is <= `episode` and, for events logged
// during an episode (they carry "update"), whose "update" is <= `updates`. Events a killed run
// logged after its newest checkpoint (passes, prefills, a startup evaluation of its own) are
// dropped, so the log continues exactly where the state does.
void KeepEventsUpTo(const std::string& path, const std::string& checkpoint_name, std::int64_t episode,
                    std::int64_t updates);

}  // namespace coopnav::detail
