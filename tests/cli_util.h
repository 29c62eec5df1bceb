#pragma once
// Helpers for tests that run the regiontrack binary: run a command line, read a file whole.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace rt::test {

struct CliResult {
  int status = -1;
  std::string output;  // stdout and stderr together
};

/// Runs `env binary args` through the shell and returns its exit status and output.
inline CliResult RunBinary(const std::string& binary, const std::string& args,
                           const std::string& env = "") {
  const std::string command = env + " " + binary + " " + args + " 2>&1";
  CliResult result;
  std::FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return result;
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) result.output.append(buffer, n);
  const int raw = ::pclose(pipe);
  result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return result;
}

inline std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

}  // namespace rt::test
