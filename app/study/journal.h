#pragma once
/// The study journal, OUT/journal.jsonl: the durable record of every finished simulation.
///
/// The first line is a header (the study's fingerprint and the digests of the files its scenes
/// read); every further line is one finished
/// (cell, run, controller) task as compact JSON, appended as soon as it finishes (together with any
/// that finished at the same moment, in one write()) and fsync()ed, so that a SIGKILL at any
/// moment loses at most the tasks being written: a line cut short has no final newline and is
/// dropped (and cut off) when the journal is read to resume.
/// Every output of a study is made from the journal's records, never from memory, so a study
/// resumed any number of times ends with exactly the files of an uninterrupted one. Every line
/// is sealed by the SHA-256 of its JSON, and every field is typed and checked when read: a line
/// changed after it was written is refused, never trusted.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace rt {

/// One finished simulation of a study.
struct TaskRecord {
  int64_t cell = 0;  ///< the sweep's cell (0 without a sweep)
  int64_t run = 0;
  std::string controller;
  uint64_t seed = 0;
  /// success | failure (ran to the end, missed a criterion) | stopped (diverged, non-finite,
  /// safety stop) | invalid (the sampled scene did not load) | error (an exception)
  std::string status;
  std::vector<std::string> values;             ///< the sample columns of runs.csv
  std::vector<std::vector<double>> per_robot;  ///< per per-robot parameter
  std::string summary_json;  ///< the run's summary.json object (SummaryJson); empty if none
  std::string error;         ///< invalid / error: what went wrong
  int rank = 0;              ///< the MPI rank that ran it (timing.csv only)
  int64_t line = 0;          ///< its line in the journal (1-based) when read back; not written
};

/// The journal format written and read: 2, every line sealed by a SHA-256 checksum. Format 1
/// (records without checksums) is refused.
constexpr int kJournalFormat = 2;

/// A compact JSON object's text sealed: its checksum appended as a last member "sha256" (the
/// SHA-256 of the text given). Every journal line is sealed.
std::string SealLine(const std::string& json_object);

/// The record as one journal line: compact JSON ending in "sha256" (the SHA-256 of the line's
/// JSON without it) and '\n'.
std::string RecordLine(const TaskRecord& record);
/// A journal line back (without or with its '\n'). nullopt, with the reason in `problem`, when
/// it is not a record: a checksum that does not match, a missing, unknown or mistyped field, a
/// number out of range, a status outside the five, or fields that contradict each other (a
/// summary for an invalid run, none for a finished one, a summary whose success or seed is not
/// the record's, an error message on a run that ran).
std::optional<TaskRecord> ParseRecordLine(const std::string& line, std::string* problem = nullptr);

/// A file a study's scenes read, and the digest of its bytes when the study started.
struct InputDigest {
  std::string path;
  std::string digest;  ///< 16 hex digits of FNV-1a 64 over the file's bytes
};

struct JournalHeader {
  std::string fingerprint;          ///< Study::fingerprint
  std::string study;                ///< the study file it was started from
  std::string version;              ///< regiontrack version
  std::vector<InputDigest> inputs;  ///< the files the study's scenes read (Study::inputs)
  int format = kJournalFormat;      ///< as read; only kJournalFormat is accepted
};

struct JournalContents {
  std::optional<JournalHeader> header;
  std::vector<TaskRecord> records;  ///< in file order (up to the first bad line)
  uint64_t valid_bytes = 0;         ///< length of the complete, readable prefix
  bool truncated_tail = false;      ///< a last line without its newline (a killed write)
  /// The first complete line that is not a sealed, well-formed record (or a header of another
  /// format or with a broken seal), and why; 0 and "" when every line is good. A journal with a
  /// problem must not be continued.
  int64_t problem_line = 0;
  std::string problem;
};

/// Reads a journal; a missing file gives empty contents. Throws std::runtime_error on I/O.
JournalContents ReadJournal(const std::filesystem::path& path);

/// An open journal, appended to by one thread.
class Journal {
 public:
  /// Creates a journal with its header (through the output writer: a unique temporary,
  /// fsynced, renamed into place).
  static Journal Create(const std::filesystem::path& path, const JournalHeader& header);
  /// Opens an existing journal for appending, cutting it to `valid_bytes` first.
  static Journal Continue(const std::filesystem::path& path, uint64_t valid_bytes);
  Journal(Journal&& other) noexcept;
  Journal& operator=(Journal&&) = delete;
  ~Journal();

  /// Appends whole lines (each ending in '\n') with one write and fsyncs.
  /// Throws std::runtime_error.
  void Append(const std::string& line);

 private:
  Journal(std::filesystem::path path, int fd) : path_(std::move(path)), fd_(fd) {}
  std::filesystem::path path_;
  int fd_ = -1;
};

}  // namespace rt
