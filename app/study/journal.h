#pragma once
/// The study journal, OUT/journal.jsonl: the durable record of every finished simulation.
///
/// The first line is a header (the study's fingerprint); every further line is one finished
/// (cell, run, controller) task as compact JSON, appended as soon as it finishes (together with any
/// that finished at the same moment, in one write()) and fsync()ed, so that a SIGKILL at any
/// moment loses at most the tasks being written: a line cut short has no final newline and is
/// dropped (and cut off) when the journal is read to resume.
/// Every output of a study is made from the journal's records, never from memory, so a study
/// resumed any number of times ends with exactly the files of an uninterrupted one.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace rt {

/// One finished simulation of a study.
struct TaskRecord {
  int64_t cell = 0;  ///< the sweep's cell (0 without a sweep; absent in older journals)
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
};

/// The record as one journal line (compact JSON, ending in '\n').
std::string RecordLine(const TaskRecord& record);
/// A journal line back (without or with its '\n'); nullopt when it is not a record.
std::optional<TaskRecord> ParseRecordLine(const std::string& line);

struct JournalHeader {
  std::string fingerprint;  ///< Study::fingerprint
  std::string study;        ///< the study file it was started from
  std::string version;      ///< regiontrack version
};

struct JournalContents {
  std::optional<JournalHeader> header;
  std::vector<TaskRecord> records;  ///< in file order
  uint64_t valid_bytes = 0;         ///< length of the complete, readable prefix
  bool truncated_tail = false;      ///< a last line without its newline (a killed write)
  int bad_lines = 0;                ///< complete lines that were not records (skipped)
};

/// Reads a journal; a missing file gives empty contents. Throws std::runtime_error on I/O.
JournalContents ReadJournal(const std::filesystem::path& path);

/// An open journal, appended to by one thread.
class Journal {
 public:
  /// Creates a journal with its header (written to a temporary file and renamed into place).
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
