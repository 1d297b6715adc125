#include "train/run_directory.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"

namespace coopnav::detail {
namespace fs = std::filesystem;

void RunDirectory::Create(const std::string& config_json, const std::string& csv_header) const {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  COOPNAV_THROW_UNLESS(!ec && fs::is_directory(dir_), dir_ << ": cannot create the run directory (" << ec.message() << ")");
  WriteFileAtomic(config(), config_json);
  if (!fs::exists(episodes())) WriteFileAtomic(episodes(), csv_header + "\n");
}

void RunDirectory::AppendEvent(const std::string& json_line) const {
  std::ofstream out(events(), std::ios::app);
  out << json_line << "\n";
}

void RunDirectory::AppendEpisode(const TrainEpisodeLog& log) const {
  std::ofstream out(episodes(), std::ios::app);
  out << EpisodesCsvRow(log);
}

void RunDirectory::TrimLogs(const std::string& csv_header, const std::string& checkpoint_name, std::int64_t episode,
                            std::int64_t updates) const {
  KeepLogRowsUpTo(episodes(), csv_header, episode);
  if (fs::exists(events())) KeepEventsUpTo(events(), checkpoint_name, episode, updates);
}

void KeepLogRowsUpTo(const std::string& path, const std::string& header, std::int64_t limit) {
  const std::string text = ReadFile(path, std::size_t{1} << 30);
  const auto columns = std::count(header.begin(), header.end(), ',');
  const std::string header_start = header.substr(0, header.find(',') + 1);
  std::string kept = header + "\n";
  std::size_t begin = 0;
  for (std::size_t end; (end = text.find('\n', begin)) != std::string::npos; begin = end + 1) {
    const std::string line = text.substr(begin, end - begin);
    if (std::count(line.begin(), line.end(), ',') != columns || line.rfind(header_start, 0) == 0) continue;
    const std::string first = line.substr(0, line.find(','));
    if (!first.empty() && first.size() < 19 && first.find_first_not_of("0123456789") == std::string::npos &&
        std::stoll(first) <= limit) {
      kept += line + "\n";
    }
  }
  WriteFileAtomic(path, kept);
}

void KeepEventsUpTo(const std::string& path, const std::string& checkpoint_name, std::int64_t episode,
                    std::int64_t updates) {
  const std::string text = ReadFile(path, std::size_t{1} << 30);
  std::vector<std::string> lines;
  std::vector<Json> events;
  std::size_t cut = std::string::npos;  // index of the checkpoint's own event
  std::size_t begin = 0;
  for (std::size_t end; (end = text.find('\n', begin)) != std::string::npos; begin = end + 1) {
    Json e = Json::parse(text.substr(begin, end - begin), nullptr, /*allow_exceptions=*/false);
    if (!e.is_object() || !e.contains("episode") || !e["episode"].is_number_integer()) continue;  // half-written
    if (e.value("event", "") == "checkpoint" && e.value("path", "") == checkpoint_name) cut = events.size();
    lines.push_back(text.substr(begin, end - begin));
    events.push_back(std::move(e));
  }
  std::string kept;
  for (std::size_t k = 0; k < events.size(); ++k) {
    const Json& e = events[k];
    const bool seen = cut != std::string::npos
                          ? k <= cut
                          : e["episode"].get<std::int64_t>() <= episode &&
                                !(e.contains("update") && e["update"].is_number_integer() && e["update"].get<std::int64_t>() > updates);
    if (seen) kept += lines[k] + "\n";
  }
  WriteFileAtomic(path, kept);
}

}  // namespace coopnav::detail
