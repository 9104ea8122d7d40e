// The input fuzz test's cases for the commands other than check and run's scenario: damaged copies
// of a finished run directory (events.log and summary.json cut, corrupted, re-ordered, with nasty
// values) given to render, replay, plot and merge, and bad command lines for every command.
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "input_fuzz.hpp"

namespace mrnav::fuzz {
namespace fs = std::filesystem;
namespace {

std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}
void write(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << text;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string line;
  while (std::getline(s, line)) out.push_back(line);
  return out;
}
std::string join(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

/// One field of one line replaced by a value that readers choke on.
std::string nasty_field(const std::string& text, Rng& rng) {
  static const std::vector<std::string> values = {"nan", "inf", "-inf", "1e308", "-1", "2147483648", "-2147483649",
                                                  "99999999999999999999", "abc", "", "0x10", "1e-320", "2000000000"};
  std::vector<std::string> lines = lines_of(text);
  if (lines.empty()) return text;
  std::string& line = lines[static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(lines.size()) - 1))];
  std::vector<std::string> words;
  std::stringstream s(line);
  for (std::string w; s >> w;) words.push_back(w);
  if (words.size() < 2) return join(lines);
  words[static_cast<std::size_t>(rng.uniform_int(1, static_cast<std::int64_t>(words.size()) - 1))] = pick(values, rng);
  line.clear();
  for (const std::string& w : words) line += (line.empty() ? "" : " ") + w;
  return join(lines);
}

/// A damaged text of a run file, and what was done.
std::string damage(std::string text, bool json, Rng& rng, std::string& what) {
  const auto at = [&] { return static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(text.size()))); };
  std::vector<std::string> lines = lines_of(text);
  switch (rng.uniform_int(0, json ? 9 : 8)) {
    case 0: { const std::size_t n = at(); what = "cut at byte " + std::to_string(n); return text.substr(0, n); }
    case 1: {
      for (int k = 0; k < 8 && !text.empty(); ++k) text[at() % text.size()] = static_cast<char>(rng.uniform_int(0, 255));
      what = "8 bytes changed";
      return text;
    }
    case 2: {
      for (int k = 0; k < 5 && !lines.empty(); ++k) lines.erase(lines.begin() + rng.uniform_int(0, static_cast<std::int64_t>(lines.size()) - 1));
      what = "5 lines deleted";
      return join(lines);
    }
    case 3: {
      for (int k = 0; k < 5 && lines.size() > 1; ++k)
        std::swap(lines[static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(lines.size()) - 1))], lines.back());
      what = "lines re-ordered";
      return join(lines);
    }
    case 4: what = "a nasty field"; return nasty_field(text, rng);
    case 5: what = "empty"; return "";
    case 6: {
      std::string junk;
      for (int k = 0; k < 2048; ++k) junk += static_cast<char>(rng.uniform_int(0, 255));
      what = "random bytes";
      return junk;
    }
    case 7:
      what = "nasty header";
      return (json ? "" : pick(std::vector<std::string>{"# robots 2000000000\n", "# robots -5\n",
                                                          "# workspace 1e308 1e308 1e308 -1e308 -1e308 -1e308\n",
                                                          "# robot_size 0 0 0\n", "# workspace nan nan nan 1 1 1\n"},
                                 rng)) +
             text;
    case 8: what = "a line of an unknown record"; return text + "Z 1 2 3\nS 1\n";
    default:
      what = "a nasty summary value";
      return pick(std::vector<std::string>{R"({"scenario": "x", "seed": 1, "modules": "sh", "sim_time_s": 1, "robots": 1e30, "tasks": 1, "tasks_collided": 0, "tasks_completed": 0, "robots_deadlocked": 0, "avg_navigation_duration_s": 0, "log_hash": "0"})",
                                           R"({"scenario": "x", "seed": -1, "modules": "qq", "sim_time_s": "x", "robots": -2, "tasks": -1, "tasks_collided": 5, "tasks_completed": 9, "robots_deadlocked": 7, "avg_navigation_duration_s": -1, "log_hash": 3})",
                                           std::string(200000, '[') + std::string(200000, ']'),
                                           R"({"scenario": "x", "seed": 18446744073709551615, "modules": "lh,mh,sh", "sim_time_s": 1e308, "robots": 2147483647, "tasks": 1000000000000, "tasks_collided": 1000000000000, "tasks_completed": 0, "robots_deadlocked": 2147483647, "avg_navigation_duration_s": 1e308, "log_hash": ""})"},
                  rng);
  }
}

/// A copy of the base run directory with one file damaged; the commands that read it.
void damaged_dir(const RunDirs& d, int k, Rng& rng, std::vector<Case>& out) {
  const fs::path dir = fs::path(d.work) / ("damaged" + std::to_string(k));
  fs::remove_all(dir);
  fs::copy(d.base, dir, fs::copy_options::recursive);
  fs::remove(dir / "render.png");
  const bool json = rng.bernoulli(0.4);
  const fs::path file = dir / (json ? "summary.json" : "events.log");
  std::string what;
  if (rng.bernoulli(0.1)) {
    fs::remove(file);
    if (rng.bernoulli(0.5)) fs::create_directory(file);
    what = "replaced by a directory or removed";
  } else {
    write(file, damage(read(file), json, rng, what));
  }
  const std::string label = file.filename().string() + " " + what + " (" + dir.string() + ")";
  const std::string o = (fs::path(d.work) / ("out" + std::to_string(k))).string();
  out.push_back({"render, " + label, {d.program, "render", dir.string(), "--out", o + ".png"}, ""});
  out.push_back({"replay, " + label, {d.program, "replay", dir.string(), "--out", o + ".html"}, ""});
  out.push_back({"plot, " + label, {d.program, "plot", dir.string(), "--out", o + "_plots"}, ""});
  out.push_back({"merge, " + label, {d.program, "merge", dir.string(), "--out", o + "_merge"}, ""});
}

/// Command lines with unknown flags, bad values, missing or unwritable paths.
void flag_cases(const RunDirs& d, const std::string& scenario, std::vector<Case>& out) {
  const std::string w = d.work, p = d.program, base = d.base;
  const std::string file = w + "/a_file", fifo = w + "/a_fifo.yaml", csv = w + "/bad.csv", empty = w + "/empty_dir";
  write(file, "x\n");
  write(csv, "scenario,combination\n\xff\xfe,1e999\n" + std::string(100000, ',') + "\n");
  fs::create_directories(empty);
  ::mkfifo(fifo.c_str(), 0644);
  const std::vector<std::vector<std::string>> lines = {
      {"run", scenario, "--duration", "-1"}, {"run", scenario, "--duration", "abc"}, {"run", scenario, "--duration", "nan"},
      {"run", scenario, "--duration", "inf"}, {"run", scenario, "--duration", "1e400"}, {"run", scenario, "--robots", "0"},
      {"run", scenario, "--robots", "-3"}, {"run", scenario, "--robots", "1e20"}, {"run", scenario, "--robots", "100000"},
      {"run", scenario, "--seed", "-1"}, {"run", scenario, "--seed", "18446744073709551616"},
      {"run", scenario, "--modules", "xx"}, {"run", scenario, "--modules", ""}, {"run", scenario, "--max-memory-gb", "0"},
      {"run", scenario, "--max-memory-gb", "nan"}, {"run", scenario, "--max-slowdown", "-1"}, {"run", scenario, "--bogus"},
      {"run", scenario, "--mh-record-every", "0"}, {"run", scenario, "--out", "/proc/mrnav_fuzz"},
      {"run", scenario, "--out", file}, {"run", scenario, "--out", "/dev/null/x"}, {"run"}, {"run", scenario, scenario},
      {"run", w}, {"run", "/dev/null"}, {"run", "/dev/zero"}, {"run", fifo}, {"run", w + "/missing.yaml"},
      {"run", scenario, "--duration", "0.1", "--mh-record", "/proc/mrnav_fuzz/x"},
      {"check"}, {"check", w + "/missing.yaml"}, {"check", w}, {"check", fifo}, {"check", "/dev/zero"},
      {"check", scenario, "--max-memory-gb", "1e-9"}, {"check", scenario, "--max-slowdown", "1e-9"},
      {"check", scenario, "--max-startup-s", "1e-9"}, {"check", scenario, "--robots", "2147483647"},
      {"render", w + "/missing"}, {"render", base, "--view", "x"}, {"render", base, "--size", "1"},
      {"render", base, "--size", "99999"}, {"render", base, "--format", "gif"}, {"render", base, "--out", "/proc/x.png"},
      {"render", base, "--out", w + "/x.jpg"}, {"render", empty}, {"render", file},
      {"replay", base, "--max-samples", "0"}, {"replay", base, "--max-samples", "-5"},
      {"replay", base, "--max-samples", "99999999999"}, {"replay", base, "--out", "/proc/x.html"}, {"replay", empty},
      {"plot", base, "--format", "gif"}, {"plot", base, "--out", "/proc/plots"}, {"plot", base, "--out", file},
      {"plot", empty}, {"plot-ablation", w + "/missing.csv"}, {"plot-ablation", csv}, {"plot-ablation", file},
      {"plot-ablation", csv, "--out", "/proc/x.png"}, {"merge", w + "/missing"}, {"merge", empty},
      {"merge", base, "--out", "/proc/x"}, {"merge", base, "--out", file},
      {"ablation", scenario, "--jobs", "0", "--out", w + "/abl"}, {"ablation", scenario, "--seeds", "3-1", "--out", w + "/abl"},
      {"ablation", scenario, "--seeds", "1-1000000000", "--out", w + "/abl"},
      {"ablation", scenario, "--seeds", "abc", "--out", w + "/abl"},
      {"ablation", scenario, "--jobs", "100000", "--out", w + "/abl"},
      {"ablation", scenario, "--seeds", "1-99999,100000-199999", "--out", w + "/abl"},
      {"ablation", scenario, "--combinations", "XX", "--out", w + "/abl"},
      {"ablation", scenario, "--duration", "-1", "--out", w + "/abl"}, {"ablation", scenario},
      {"ablation", scenario, "--out", "/proc/x"}, {"ablation", w + "/missing.yaml", "--out", w + "/abl"},
      {"ablation", fifo, "--out", w + "/abl"},
      {"long-run", scenario, "--chunk", "0", "--out", w + "/long"}, {"long-run", scenario, "--chunk", "-1", "--out", w + "/long"},
      {"long-run", scenario, "--duration", "-1", "--out", w + "/long"}, {"long-run", scenario},
      {"long-run", scenario, "--out", "/proc/x"}, {"long-run", fifo, "--out", w + "/long"},
      {"bench", "circle", "--trials", "1", "--out", w + "/bench"}, {"bench", "rmader-circle", "--out", w + "/bench"},
      {"bench", "rmader-circle", "--trials", "0", "--out", w + "/bench"},
      {"bench", "rmader-circle", "--trials", "1", "--delays", "5-1", "--out", w + "/bench"},
      {"bench", "rmader-circle", "--trials", "1", "--delays", "99999999", "--out", w + "/bench"},
      {"bench", "rmader-circle", "--trials", "1", "--jobs", "0", "--out", w + "/bench"},
      {"bench", "rmader-circle", "--trials", "1", "--scenario", fifo, "--out", w + "/bench"},
      {"bench", "rmader-circle", "--trials", "1", "--scenario", w + "/missing.yaml", "--out", w + "/bench"},
      {"bench", "mader-circle", "--trials", "1", "--out", "/proc/x"},
      {"bogus"}, {"--bogus"}, {"--help"}, {"--version"}, {"check", "--help"}, {"run", "--help"}, {"reference", "x"}};
  for (const auto& l : lines) {
    Case c{"flags:", {p}, ""};
    for (const std::string& a : l) {
      c.argv.push_back(a);
      c.label += " " + (a.empty() ? std::string("''") : a);
    }
    out.push_back(c);
  }
}

}  // namespace

std::vector<Case> command_cases(const RunDirs& dirs, const std::string& scenario, Rng& rng, int damaged_dirs) {
  std::vector<Case> out;
  flag_cases(dirs, scenario, out);
  for (int k = 0; k < damaged_dirs; ++k) damaged_dir(dirs, k, rng, out);
  return out;
}

}  // namespace mrnav::fuzz
