#include "app/study/journal.h"

#include "app/common/output_writer.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "app/output/run_outputs.h"
#include "app/sim/simulation.h"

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

constexpr const char* kSealKey = ",\"sha256\":\"";
constexpr size_t kShaHexLength = 64;

std::string Sha256Hex(std::string_view bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &length, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256 failed (OpenSSL)");
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned int k = 0; k < length; ++k) {
    hex += kHex[md[k] >> 4];
    hex += kHex[md[k] & 15];
  }
  return hex;
}

/// A compact JSON object with its checksum as a last member: {...,"sha256":"<hex>"}, the
/// SHA-256 of the object's text without that member.
std::string Seal(const std::string& object) {
  return object.substr(0, object.size() - 1) + kSealKey + Sha256Hex(object) + "\"}";
}

/// The text a sealed line was sealed over; "" and the reason when the seal is missing or does
/// not match.
std::string Unseal(const std::string& line, std::string& reason) {
  const size_t tail = std::strlen(kSealKey) + kShaHexLength + 2;
  const size_t at = line.size() >= tail ? line.size() - tail : std::string::npos;
  if (at == std::string::npos || line.compare(at, std::strlen(kSealKey), kSealKey) != 0 ||
      line.compare(line.size() - 2, 2, "\"}") != 0) {
    reason = "no checksum (a journal line ends in \"sha256\": the SHA-256 of the rest)";
    return "";
  }
  std::string body = line.substr(0, at) + "}";
  const std::string given = line.substr(at + std::strlen(kSealKey), kShaHexLength);
  if (Sha256Hex(body) != given) {
    reason =
        "the checksum does not match the contents (the line was changed after it was "
        "written)";
    return "";
  }
  return body;
}

const char* TypeName(const Json& v) { return v.type_name(); }

/// summary.json's keys and the JSON kind of each (numbers may be null: non-finite), from the
/// writer itself; `optional`: the keys only a scene with obstacles has.
struct SummarySchema {
  Json all;
  std::set<std::string> required;
};

const SummarySchema& Schema() {
  static const SummarySchema schema = [] {
    SummarySchema s;
    // every optional key present: a summary with obstacles, both inside times and a reason
    // (made on the heap: GCC 12's -Wmaybe-uninitialized misreads the optional string of a
    // RunSummary on the stack under -O1 with the sanitizers)
    const auto full = std::make_unique<RunSummary>();
    full->has_obstacles = true;
    full->time_all_inside = 1.0;
    full->time_all_inside_strict = 1.0;
    full->failure_reason = std::string();
    s.all = Json::parse(SummaryJson(*full));
    const Json plain = Json::parse(SummaryJson(RunSummary{}));
    for (const auto& item : plain.items()) s.required.insert(item.key());
    return s;
  }();
  return schema;
}

bool SameKind(const Json& expected, const Json& v) {
  if (expected.is_number() || expected.is_string())
    return v.is_null() || v.type() == expected.type() || (expected.is_number() && v.is_number());
  if (expected.is_boolean()) return v.is_boolean();
  if (expected.is_array()) {
    if (!v.is_array()) return false;
    return std::all_of(v.begin(), v.end(), [](const Json& item) { return item.is_string(); });
  }
  if (expected.is_object()) {
    if (!v.is_object()) return false;
    return std::all_of(v.begin(), v.end(),
                       [](const Json& item) { return item.is_number() || item.is_null(); });
  }
  return v.type() == expected.type();
}

/// "" when `summary` has summary.json's keys, each of its kind.
std::string SummaryProblem(const Json& summary) {
  const SummarySchema& schema = Schema();
  for (const auto& item : summary.items()) {
    if (!schema.all.contains(item.key())) return "summary: unknown key " + item.key();
    const Json& expected = schema.all.at(item.key());
    if (!SameKind(expected, item.value()))
      return "summary." + item.key() + ": expected " +
             (expected.is_array()    ? std::string("a list of strings")
              : expected.is_object() ? std::string("a map of numbers")
                                     : std::string(TypeName(expected))) +
             ", got " + TypeName(item.value());
  }
  for (const std::string& key : schema.required)
    if (!summary.contains(key)) return "summary: lacks " + key;
  return "";
}

const std::set<std::string> kStatuses = {"success", "failure", "stopped", "invalid", "error"};
const std::vector<std::string> kRecordKeys = {"cell",   "run",    "controller", "seed",
                                              "status", "values", "per_robot",  "summary",
                                              "error",  "rank"};

/// A record from its sealed line; nullopt and the reason when it is not one.
std::optional<TaskRecord> ParseRecord(const std::string& line, std::string& reason) {
  const std::string body = Unseal(line, reason);
  if (body.empty()) return std::nullopt;
  Json j;
  try {
    j = Json::parse(body);
  } catch (const Json::exception&) {
    reason = "is not JSON";
    return std::nullopt;
  }
  auto fail = [&](const std::string& why) {
    reason = why;
    return std::nullopt;
  };
  if (!j.is_object()) return fail("is not a JSON object");
  for (const auto& item : j.items())
    if (std::find(kRecordKeys.begin(), kRecordKeys.end(), item.key()) == kRecordKeys.end())
      return fail("unknown key " + item.key());
  for (const std::string& key : kRecordKeys)
    if (!j.contains(key)) return fail("lacks " + key);
  TaskRecord r;
  auto count = [&](const char* key, int64_t& to) {
    const Json& v = j.at(key);
    if (!v.is_number_integer() ||
        (v.is_number_unsigned() && v.get<uint64_t>() > uint64_t{INT64_MAX}) ||
        v.get<int64_t>() < 0) {
      reason = std::string(key) + ": expected a count (an integer >= 0), got " + v.dump();
      return false;
    }
    to = v.get<int64_t>();
    return true;
  };
  int64_t rank = 0;
  if (!count("cell", r.cell) || !count("run", r.run) || !count("rank", rank)) return std::nullopt;
  if (rank > INT32_MAX) return fail("rank: out of range, got " + std::to_string(rank));
  r.rank = static_cast<int>(rank);
  const Json& controller = j.at("controller");
  if (!controller.is_string() || controller.get<std::string>().empty())
    return fail("controller: expected a controller's name, got " + controller.dump());
  r.controller = controller.get<std::string>();
  if (!j.at("seed").is_number_unsigned())
    return fail("seed: expected an unsigned 64-bit integer, got " + j.at("seed").dump());
  r.seed = j.at("seed").get<uint64_t>();
  const Json& status = j.at("status");
  if (!status.is_string() || !kStatuses.count(status.get<std::string>()))
    return fail("status: expected success, failure, stopped, invalid or error, got " +
                status.dump());
  r.status = status.get<std::string>();
  const Json& values = j.at("values");
  if (!values.is_array() ||
      !std::all_of(values.begin(), values.end(), [](const Json& v) { return v.is_string(); }))
    return fail("values: expected a list of strings");
  r.values = values.get<std::vector<std::string>>();
  const Json& per_robot = j.at("per_robot");
  if (!per_robot.is_array() ||
      !std::all_of(per_robot.begin(), per_robot.end(), [](const Json& list) {
        return list.is_array() &&
               std::all_of(list.begin(), list.end(), [](const Json& v) { return v.is_number(); });
      }))
    return fail("per_robot: expected lists of numbers");
  r.per_robot = per_robot.get<std::vector<std::vector<double>>>();
  const Json& error = j.at("error");
  if (!error.is_string()) return fail("error: expected a string, got " + error.dump());
  r.error = error.get<std::string>();

  // the fields must agree with each other and with the status
  const bool ran = r.status == "success" || r.status == "failure" || r.status == "stopped";
  const Json& summary = j.at("summary");
  if (ran) {
    if (!summary.is_object())
      return fail("summary: a " + r.status + " run has its summary, got " + summary.dump());
    if (const std::string p = SummaryProblem(summary); !p.empty()) return fail(p);
    const bool success = summary.at("success").get<bool>();
    const bool completed = summary.at("completed").get<bool>();
    if (success != (r.status == "success") || completed != (r.status != "stopped"))
      return fail(fmt::format("status {} contradicts its summary (completed {}, success {})",
                              r.status, completed, success));
    if (!summary.at("seed").is_number_unsigned() || summary.at("seed").get<uint64_t>() != r.seed)
      return fail("summary.seed " + summary.at("seed").dump() + " is not the record's seed " +
                  std::to_string(r.seed));
    if (!r.error.empty()) return fail("error: a " + r.status + " run has no error message");
    r.summary_json = Dump(summary);
  } else {
    if (!summary.is_null())
      return fail("summary: an " + r.status + " run has none (null), got " + TypeName(summary));
    if (r.error.empty()) return fail("error: an " + r.status + " run says what went wrong");
  }
  return r;
}

/// The header from the first line: nullopt when it is not a journal of ours; a header with
/// `reason` set when it is one that must not be continued (another format, a broken seal).
std::optional<JournalHeader> ParseHeader(const std::string& line, std::string& reason) {
  Json j;
  try {
    // the seal is checked after the tag: a file that is not a journal is told as such
    j = Json::parse(line);
  } catch (const Json::exception&) {
    return std::nullopt;
  }
  if (!j.is_object() || !j.contains("journal") || j.at("journal") != kJournalTag)
    return std::nullopt;
  JournalHeader h;
  const Json& format = j.value("format", Json(1));
  h.format = format.is_number_integer() ? format.get<int>() : 0;
  if (h.format != kJournalFormat) {
    h.version = j.value("regiontrack", Json("")).is_string() ? j.value("regiontrack", "") : "";
    reason = fmt::format(
        "a journal of format {} ({}), which this regiontrack does not continue (it reads format "
        "{}: records sealed by a checksum)",
        format.dump(), h.version.empty() ? "an older regiontrack" : "regiontrack " + h.version,
        kJournalFormat);
    return h;
  }
  if (Unseal(line, reason).empty()) {
    reason = "header: " + reason;
    return h;
  }
  try {
    h.fingerprint = j.at("fingerprint").get<std::string>();
    h.study = j.at("study").get<std::string>();
    h.version = j.at("regiontrack").get<std::string>();
    for (const Json& f : j.at("inputs"))
      h.inputs.push_back(
          InputDigest{f.at("file").get<std::string>(), f.at("fnv1a64").get<std::string>()});
  } catch (const Json::exception& e) {
    reason = std::string("the header is not complete: ") + e.what();
  }
  return h;
}

}  // namespace

std::string SealLine(const std::string& json_object) { return Seal(json_object); }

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
  return Seal(Dump(j)) + "\n";
}

std::optional<TaskRecord> ParseRecordLine(const std::string& line, std::string* problem) {
  std::string reason;
  const bool newline = !line.empty() && line.back() == '\n';
  std::optional<TaskRecord> record =
      ParseRecord(newline ? line.substr(0, line.size() - 1) : line, reason);
  if (!record && problem) *problem = reason;
  return record;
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
  int64_t line_number = 0;
  bool first = true;
  while (begin < text.size()) {
    const size_t end = text.find('\n', begin);
    if (end == std::string::npos) {
      out.truncated_tail = true;  // a write cut short: not a record
      break;
    }
    const std::string line = text.substr(begin, end - begin);
    begin = end + 1;
    ++line_number;
    if (first) {
      first = false;
      std::string reason;
      out.header = ParseHeader(line, reason);
      if (!out.header) return out;  // not a journal of ours: no header, nothing valid
      if (!reason.empty()) {
        out.problem_line = 1;
        out.problem = reason;
        return out;
      }
      out.valid_bytes = begin;
      continue;
    }
    std::string reason;
    std::optional<TaskRecord> record = ParseRecord(line, reason);
    if (!record) {
      out.problem_line = line_number;
      out.problem = reason;
      return out;
    }
    record->line = line_number;
    out.records.push_back(std::move(*record));
    out.valid_bytes = begin;
  }
  return out;
}

Journal Journal::Create(const fs::path& path, const JournalHeader& header) {
  Json j;
  j["journal"] = kJournalTag;
  j["format"] = kJournalFormat;
  j["fingerprint"] = header.fingerprint;
  j["study"] = header.study;
  j["regiontrack"] = header.version;
  Json inputs = Json::array();
  for (const InputDigest& f : header.inputs)
    inputs.push_back(Json{{"file", f.path}, {"fnv1a64", f.digest}});
  j["inputs"] = inputs;
  const std::string line = Seal(Dump(j)) + "\n";
  WriteFileAtomically(path, line);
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
