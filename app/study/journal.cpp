#include "app/study/journal.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace rt {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr const char* kJournalTag = "regiontrack-study-journal";

std::string Dump(const Json& j) {
  // replace invalid UTF-8 (from a file name in an error message) rather than throw
  return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

[[noreturn]] void IoError(const std::string& what, const fs::path& path) {
  throw std::runtime_error(what + " " + path.string() + ": " + std::strerror(errno));
}

void WriteAll(int fd, const std::string& text, const fs::path& path) {
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) IoError("cannot write", path);
    done += static_cast<size_t>(n);
  }
}

void SyncDirectory(const fs::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

std::string RecordLine(const TaskRecord& r) {
  Json j;
  j["cell"] = r.cell;
  j["run"] = r.run;
  j["controller"] = r.controller;
  j["seed"] = r.seed;
  j["status"] = r.status;
  j["values"] = r.values;
  j["per_robot"] = r.per_robot;
  j["summary"] = r.summary_json.empty() ? Json(nullptr) : Json::parse(r.summary_json);
  j["error"] = r.error;
  j["rank"] = r.rank;
  return Dump(j) + "\n";
}

std::optional<TaskRecord> ParseRecordLine(const std::string& line) {
  try {
    const Json j = Json::parse(line);
    if (!j.is_object() || !j.contains("run") || !j.contains("status")) return std::nullopt;
    TaskRecord r;
    r.cell = j.value("cell", int64_t{0});
    r.run = j.at("run").get<int64_t>();
    r.controller = j.at("controller").get<std::string>();
    r.seed = j.at("seed").get<uint64_t>();
    r.status = j.at("status").get<std::string>();
    r.values = j.at("values").get<std::vector<std::string>>();
    r.per_robot = j.at("per_robot").get<std::vector<std::vector<double>>>();
    if (!j.at("summary").is_null()) r.summary_json = Dump(j.at("summary"));
    r.error = j.at("error").get<std::string>();
    r.rank = j.value("rank", 0);
    return r;
  } catch (const Json::exception&) {
    return std::nullopt;
  }
}

JournalContents ReadJournal(const fs::path& path) {
  JournalContents out;
  std::error_code ec;
  if (!fs::exists(path, ec)) return out;
  std::ifstream in(path, std::ios::binary);
  if (!in) IoError("cannot read", path);
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();

  size_t begin = 0;
  bool first = true;
  while (begin < text.size()) {
    const size_t end = text.find('\n', begin);
    if (end == std::string::npos) {
      out.truncated_tail = true;  // a write cut short: not a record
      break;
    }
    const std::string line = text.substr(begin, end - begin);
    begin = end + 1;
    if (first) {
      first = false;
      try {
        const Json j = Json::parse(line);
        if (j.value("journal", "") == kJournalTag) {
          out.header = JournalHeader{j.value("fingerprint", ""), j.value("study", ""),
                                     j.value("regiontrack", "")};
          out.valid_bytes = begin;
          continue;
        }
      } catch (const Json::exception&) {
      }
      return out;  // not a journal of ours: no header, nothing valid
    }
    if (std::optional<TaskRecord> record = ParseRecordLine(line)) {
      out.records.push_back(std::move(*record));
    } else {
      ++out.bad_lines;
    }
    out.valid_bytes = begin;
  }
  return out;
}

Journal Journal::Create(const fs::path& path, const JournalHeader& header) {
  Json j;
  j["journal"] = kJournalTag;
  j["format"] = 1;
  j["fingerprint"] = header.fingerprint;
  j["study"] = header.study;
  j["regiontrack"] = header.version;
  const std::string line = Dump(j) + "\n";
  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "." + std::string at -O2
  std::string temp_name = ".";
  temp_name += path.filename().string();
  temp_name += ".tmp";
  const fs::path temp = path.parent_path() / temp_name;
  const int tfd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (tfd < 0) IoError("cannot create", temp);
  WriteAll(tfd, line, temp);
  if (::fsync(tfd) != 0) IoError("cannot write", temp);
  ::close(tfd);
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) throw std::runtime_error("cannot rename " + temp.string() + " to " + path.string());
  SyncDirectory(path.parent_path());
  return Continue(path, line.size());
}

Journal Journal::Continue(const fs::path& path, uint64_t valid_bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0) IoError("cannot open", path);
  if (::ftruncate(fd, static_cast<off_t>(valid_bytes)) != 0 || ::fsync(fd) != 0) {
    ::close(fd);
    IoError("cannot cut the unfinished last line of", path);
  }
  return Journal(path, fd);
}

Journal::Journal(Journal&& other) noexcept : path_(std::move(other.path_)), fd_(other.fd_) {
  other.fd_ = -1;
}

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);
}

void Journal::Append(const std::string& line) {
  WriteAll(fd_, line, path_);
  if (::fsync(fd_) != 0) IoError("cannot sync", path_);
}

}  // namespace rt
