// `duet bench merge`: the JSON results and OMPL logs of the shards of one `duet bench platforms` run
// (`--shard i/n`) merged into those of one unsharded run (docs/cli.md).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "commands.hpp"
#include "platforms_report.hpp"
#include "query.hpp"

namespace duet::cli {

namespace {

namespace fs = std::filesystem;

/// A bad input of the merge: the message names the file, the field or line, and the value.
struct MergeError {
  std::string message;
};

[[noreturn]] void fail(const std::string& message) { throw MergeError{message}; }

// True when s is 1 to max_length decimal digits. (Hand-written: std::regex trips gcc 12's maybe-uninitialized
// warning in the sanitizer builds, where warnings are errors.)
bool digits(const std::string& s, std::size_t max_length) {
  return !s.empty() && s.size() <= max_length &&
         std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

/// "i/n" with 0 <= i < n (each at most 6 digits), else nullopt.
std::optional<std::pair<int, int>> parseShard(const std::string& s) {
  const auto slash = s.find('/');
  if (slash == std::string::npos) return std::nullopt;
  const std::string a = s.substr(0, slash), b = s.substr(slash + 1);
  if (!digits(a, 6) || !digits(b, 6)) return std::nullopt;
  const int i = std::stoi(a), n = std::stoi(b);
  if (n < 1 || i >= n) return std::nullopt;
  return std::make_pair(i, n);
}

// The "i/n" token after each "shard " in line: [begin, end) positions of the token (empty when none valid).
std::vector<std::pair<std::size_t, std::size_t>> shardTokens(const std::string& line) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  const std::string key = "shard ";
  for (std::size_t at = line.find(key); at != std::string::npos; at = line.find(key, at + 1)) {
    const std::size_t begin = at + key.size();
    std::size_t end = begin;
    while (end < line.size() && ((line[end] >= '0' && line[end] <= '9') || line[end] == '/')) ++end;
    const std::string token = line.substr(begin, end - begin);
    const auto slash = token.find('/');
    if (slash != std::string::npos && digits(token.substr(0, slash), 6) && digits(token.substr(slash + 1), 6))
      out.emplace_back(begin, end);
  }
  return out;
}

/// Checks that the shards (file, i, n) are every i of one n, each once; `what` names the kind of output.
void checkShards(const std::vector<std::pair<std::string, std::pair<int, int>>>& shards, const std::string& what) {
  const auto& [first_file, first] = shards.front();
  std::map<int, std::string> seen;
  for (const auto& [file, shard] : shards) {
    const std::string text = std::to_string(shard.first) + "/" + std::to_string(shard.second);
    if (shard.second != first.second)
      fail(file + ": shard: '" + text + "' is not a shard of the same run as " + first_file + " (shard " +
           std::to_string(first.first) + "/" + std::to_string(first.second) + ")");
    if (seen.count(shard.first)) fail(file + ": shard: '" + text + "' is also given by " + seen.at(shard.first));
    seen[shard.first] = file;
  }
  std::vector<std::string> missing;
  for (int i = 0; i < first.second; ++i)
    if (!seen.count(i)) missing.push_back(std::to_string(i) + "/" + std::to_string(first.second));
  if (!missing.empty())
    fail(what + ": shard" + (missing.size() > 1 ? "s " : " ") + joinNames(missing, " and ") + " missing (the " +
         std::to_string(seen.size()) + " given are shards of " + std::to_string(first.second) + ")");
}

// -------------------------------------------------------------------------------------------------------------
// JSON results

struct JsonShard {
  std::string file;
  nlohmann::json j;
  std::pair<int, int> shard;
};

JsonShard readJsonShard(const std::string& file) {
  auto parsed = JsonReader::parseFile(file);
  if (!parsed.ok()) fail(parsed.error().describe());
  JsonShard s{file, std::move(parsed).value(), {}};
  const JsonReader rd(file);
  try {
    if (!s.j.is_object()) rd.fail("", s.j.dump().substr(0, 40), "expected the JSON results of duet bench platforms");
    const std::string bench = rd.string(s.j, "benchmark", "");
    if (bench != "platforms") rd.fail("benchmark", bench, "expected \"platforms\" (only bench platforms runs are sharded)");
    const std::string shard = rd.string(s.j, "shard", "");
    const auto sh = parseShard(shard);
    if (!sh) rd.fail("shard", shard, "expected i/n with 0 <= i < n");
    s.shard = *sh;
    const nlohmann::json& cells = rd.require(s.j, "cells", "");
    if (!cells.is_array()) rd.fail("cells", cells.dump().substr(0, 40), "expected an array");
    std::set<std::string> names;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const std::string path = "cells[" + std::to_string(c) + "]";
      for (const char* key : {"platform", "scene", "constraint"}) (void)rd.string(cells[c], key, path);
      if (!names.insert(cellName(cells[c])).second) rd.fail(path, cellName(cells[c]), "a second cell of this name");
      if (cells[c].contains("collect_time_s")) (void)rd.number(cells[c], "collect_time_s", path);
      if (cells[c].contains("planners") && !cells[c].at("planners").is_object())
        rd.fail(path + ".planners", cells[c].at("planners").dump().substr(0, 40), "expected an object");
      for (const char* row : kPlatformRows) {
        const nlohmann::json* r = platformRow(cells[c], row);
        if (!r) continue;
        const std::string rp = std::string(row) == "duet" ? path : path + ".planners." + row;
        const nlohmann::json& runs = rd.require(*r, "runs", rp);
        if (!runs.is_array()) rd.fail(rp + ".runs", runs.dump().substr(0, 40), "expected an array");
        for (std::size_t k = 0; k < runs.size(); ++k) {
          const std::string kp = rp + ".runs[" + std::to_string(k) + "]";
          const nlohmann::json& q = rd.require(runs[k], "query", kp);
          if (!q.is_number_integer() || q.get<long long>() < 0) rd.fail(kp + ".query", q.dump(), "expected an integer >= 0");
          const std::string outcome = rd.string(runs[k], "outcome", kp);
          for (const char* key : {"t_plan_s", "t_pipe_s", "length"}) {
            const nlohmann::json& v = rd.require(runs[k], key, kp);
            if (!v.is_number() && !v.is_null()) rd.fail(kp + "." + key, v.dump(), "expected a number or null");
            if (outcome == "verified" && !v.is_number()) rd.fail(kp + "." + key, v.dump(), "a verified run needs a number");
          }
          if (runs[k].contains("failure")) (void)rd.string(runs[k], "failure", kp);
        }
      }
    }
    (void)rd.number(s.j, "time_limit_s", "");
  } catch (const JsonFieldError& e) {
    fail(e.error.describe());
  }
  return s;
}

nlohmann::json mergeJson(std::vector<JsonShard> shards) {
  std::vector<std::pair<std::string, std::pair<int, int>>> ids;
  for (const JsonShard& s : shards) ids.emplace_back(s.file, s.shard);
  checkShards(ids, "JSON results");
  std::sort(shards.begin(), shards.end(), [](const JsonShard& a, const JsonShard& b) { return a.shard < b.shard; });
  const JsonShard& first = shards.front();
  // Settings that every shard of one run shares.
  for (const JsonShard& s : shards) {
    for (const char* key :
         {"quick", "time_limit_s", "from_poses", "ends", "simplify", "route_search", "deterministic", "preimages", "clearance_m",
          "component_check"}) {
      const nlohmann::json a = first.j.value(key, nlohmann::json()), b = s.j.value(key, nlohmann::json());
      if (a != b)
        fail(s.file + ": " + key + ": differs from " + first.file + " (value '" + b.dump() + "' there '" + a.dump() +
             "'): the shards are not of one run");
    }
  }
  nlohmann::json out = first.j;
  std::vector<std::string> machines, from;
  for (const JsonShard& s : shards) {
    const std::string m = s.j.value("machine", std::string("unknown machine"));
    if (std::find(machines.begin(), machines.end(), m) == machines.end()) machines.push_back(m);
    from.push_back(s.j.at("shard").get<std::string>());
  }
  std::string machine;
  for (const std::string& m : machines) machine += (machine.empty() ? "" : "; ") + m;
  out["machine"] = machine;
  out["shard"] = "0/1";
  out["merged_from"] = from;
  nlohmann::json& cells = out["cells"];
  std::vector<std::string> names;
  for (const nlohmann::json& c : cells) names.push_back(cellName(c));
  for (nlohmann::json& cell : cells) {
    const std::string name = cellName(cell);
    double collect = 0.0;
    for (const char* row : kPlatformRows) {
      nlohmann::json* r = platformRow(cell, row);
      if (!r) continue;
      nlohmann::json runs = nlohmann::json::array();
      std::map<long long, std::string> owner;  // query -> file
      for (const JsonShard& s : shards) {
        const nlohmann::json* sc = nullptr;
        for (const nlohmann::json& c : s.j.at("cells"))
          if (cellName(c) == name) sc = &c;
        if (!sc) fail(s.file + ": cells: no cell " + name + ", which " + first.file + " has: the shards are not of one run");
        const nlohmann::json* sr = platformRow(*sc, row);
        if (!sr) fail(s.file + ": cell " + name + ": no " + row + " row, which " + first.file + " has");
        if (std::string(row) == "duet") collect += sc->value("collect_time_s", 0.0);
        for (const nlohmann::json& run : sr->at("runs")) {
          const long long q = run.at("query").get<long long>();
          if (owner.count(q))
            fail(s.file + ": cell " + name + ", " + row + ": query " + std::to_string(q) + " is also in " + owner.at(q));
          owner[q] = s.file;
          runs.push_back(run);
        }
      }
      std::stable_sort(runs.begin(), runs.end(), [](const nlohmann::json& a, const nlohmann::json& b) {
        return a.at("query").get<long long>() < b.at("query").get<long long>();
      });
      (*r)["runs"] = std::move(runs);
    }
    if (cell.contains("collect_time_s")) cell["collect_time_s"] = collect;
  }
  // Cells or rows that a later shard has and the first has not.
  for (const JsonShard& s : shards) {
    for (const nlohmann::json& c : s.j.at("cells")) {
      const std::string name = cellName(c);
      if (std::find(names.begin(), names.end(), name) == names.end())
        fail(s.file + ": cells: cell " + name + " is not in " + first.file + ": the shards are not of one run");
      const nlohmann::json& fc = *std::find_if(first.j.at("cells").begin(), first.j.at("cells").end(),
                                               [&](const nlohmann::json& x) { return cellName(x) == name; });
      for (const char* row : kPlatformRows)
        if (platformRow(c, row) && !platformRow(fc, row))
          fail(s.file + ": cell " + name + ": a " + row + " row, which " + first.file + " has not");
    }
  }
  summarizePlatforms(out);
  return out;
}

// -------------------------------------------------------------------------------------------------------------
// OMPL benchmark logs (the format the bench writes and OMPL's statistics script reads; docs/cli.md)

struct OmplPlanner {
  std::string name;
  std::vector<std::string> common, properties;
  std::vector<std::string> runs;  // value lines, "; "-terminated
};

struct OmplLog {
  std::string file;
  std::string version, experiment, host, date;
  std::vector<std::string> setup, cpu;
  std::string seed, time_limit, memory;  // whole lines
  long long runs_per_planner = 0;
  double collect_s = 0.0;
  std::vector<std::string> enums;
  std::vector<OmplPlanner> planners;
  std::pair<int, int> shard;
};

class LineReader {
 public:
  explicit LineReader(const std::string& file) : file_(file), in_(file) {
    if (!in_) fail(file + ": cannot open file");
  }
  std::string next(const std::string& expected) {
    std::string line;
    if (!std::getline(in_, line)) fail(where() + ": the log ends where " + expected + " was expected");
    ++line_;
    return line;
  }
  [[nodiscard]] bool atEnd() {
    in_ >> std::ws;
    return in_.peek() == std::char_traits<char>::eof();
  }
  [[noreturn]] void bad(const std::string& expected, const std::string& got) const {
    fail(where() + ": expected " + expected + " (got '" + got.substr(0, 80) + "')");
  }
  [[nodiscard]] std::string where() const { return file_ + ":" + std::to_string(line_); }

 private:
  std::string file_;
  std::ifstream in_;
  int line_ = 0;
};

/// The number at the start of `line` followed by `suffix` ("12 runs per planner").
long long countLine(LineReader& in, const std::string& line, const std::string& suffix) {
  const auto sp = line.find(' ');
  const std::string head = line.substr(0, sp);
  if (sp == std::string::npos || line.substr(sp) != suffix || !digits(head, 9))
    in.bad("'N" + suffix + "'", line);
  return std::stoll(head);
}

OmplLog readOmplLog(const std::string& file) {
  OmplLog log;
  log.file = file;
  LineReader in(file);
  auto prefixed = [&](const std::string& prefix) {
    const std::string line = in.next("'" + prefix + "…'");
    if (line.rfind(prefix, 0) != 0) in.bad("'" + prefix + "…'", line);
    return line.substr(prefix.size());
  };
  log.version = in.next("a version line");
  if (log.version.find(" version ") == std::string::npos) in.bad("'<program> version <v>'", log.version);
  log.experiment = prefixed("Experiment ");
  // The merged log is written to <experiment>.log: a name, not a path.
  const auto name_char = [](char c, bool first) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
           (!first && (c == '.' || c == '+' || c == '-'));
  };
  bool name_ok = !log.experiment.empty() && log.experiment.size() <= 201;
  for (std::size_t k = 0; name_ok && k < log.experiment.size(); ++k) name_ok = name_char(log.experiment[k], k == 0);
  if (!name_ok) in.bad("an experiment name (letters, digits, _ . + -)", log.experiment);
  log.host = prefixed("Running on ");
  log.date = prefixed("Starting at ");
  for (std::vector<std::string>* block : {&log.setup, &log.cpu}) {
    std::string line = in.next("'<<<|'");
    if (line != "<<<|") in.bad("'<<<|'", line);
    while ((line = in.next("'|>>>'")) != "|>>>") block->push_back(line);
  }
  auto suffixed = [&](const std::string& suffix) {
    const std::string line = in.next("'…" + suffix + "'");
    if (line.size() <= suffix.size() || line.compare(line.size() - suffix.size(), suffix.size(), suffix) != 0)
      in.bad("'…" + suffix + "'", line);
    return line;
  };
  log.seed = suffixed(" is the random seed");
  log.time_limit = suffixed(" seconds per run");
  log.memory = suffixed(" MB per run");
  log.runs_per_planner = countLine(in, in.next("the run count"), " runs per planner");
  const std::string collect = suffixed(" seconds spent to collect the data");
  try {
    std::size_t used = 0;
    log.collect_s = std::stod(collect, &used);
    if (collect.substr(used) != " seconds spent to collect the data" || !std::isfinite(log.collect_s)) throw std::invalid_argument(collect);
  } catch (const std::exception&) {
    in.bad("'<seconds> seconds spent to collect the data'", collect);
  }
  const long long enums = countLine(in, in.next("the enum count"), " enum types");
  for (long long e = 0; e < enums; ++e) log.enums.push_back(in.next("an enum line"));
  const long long planners = countLine(in, in.next("the planner count"), " planners");
  for (long long p = 0; p < planners; ++p) {
    OmplPlanner pl;
    pl.name = in.next("a planner name");
    if (pl.name.empty()) in.bad("a planner name", pl.name);
    const long long common = countLine(in, in.next("the common property count"), " common properties");
    for (long long k = 0; k < common; ++k) pl.common.push_back(in.next("a common property"));
    const long long props = countLine(in, in.next("the property count"), " properties for each run");
    for (long long k = 0; k < props; ++k) pl.properties.push_back(in.next("a property"));
    const long long runs = countLine(in, in.next("the run count"), " runs");
    for (long long k = 0; k < runs; ++k) {
      const std::string values = in.next("a run");
      long long separators = 0;
      for (std::size_t at = values.find("; "); at != std::string::npos; at = values.find("; ", at + 2)) ++separators;
      const auto semicolons = static_cast<long long>(std::count(values.begin(), values.end(), ';'));
      if (separators != props || semicolons != props || values.size() < 2 || values.compare(values.size() - 2, 2, "; ") != 0)
        in.bad(std::to_string(props) + " values each followed by '; '", values);
      pl.runs.push_back(values);
    }
    const std::string end = in.next("'.'");
    if (end != ".") in.bad("'.' (progress properties are not supported)", end);
    log.planners.push_back(std::move(pl));
  }
  if (!in.atEnd()) in.bad("the end of the log", in.next("the end"));
  // The shard is part of the setup block ("; shard i/n").
  std::optional<std::pair<int, int>> shard;
  for (const std::string& line : log.setup) {
    const auto tokens = shardTokens(line);
    if (!tokens.empty()) shard = parseShard(line.substr(tokens.front().first, tokens.front().second - tokens.front().first));
  }
  if (!shard) fail(file + ": the setup block names no shard i/n (not a log of duet bench platforms?)");
  log.shard = *shard;
  return log;
}

/// The field of `values` at `index` ("a; b; c; ").
std::string field(const std::string& values, std::size_t index) {
  std::size_t start = 0;
  for (std::size_t k = 0; k < index; ++k) start = values.find("; ", start) + 2;
  return values.substr(start, values.find("; ", start) - start);
}

/// The setup block without its shard (the rest must be equal across the shards of one run).
std::vector<std::string> unsharded(std::vector<std::string> setup) {
  for (std::string& line : setup) {
    const auto tokens = shardTokens(line);
    for (auto it = tokens.rbegin(); it != tokens.rend(); ++it) line.replace(it->first, it->second - it->first, "0/1");
  }
  return setup;
}

std::string mergeOmpl(std::vector<OmplLog> logs) {
  std::vector<std::pair<std::string, std::pair<int, int>>> ids;
  for (const OmplLog& l : logs) ids.emplace_back(l.file, l.shard);
  checkShards(ids, "OMPL logs of experiment " + logs.front().experiment);
  std::sort(logs.begin(), logs.end(), [](const OmplLog& a, const OmplLog& b) { return a.shard < b.shard; });
  const OmplLog& first = logs.front();
  auto same = [&](const OmplLog& l, const auto& a, const auto& b, const std::string& what) {
    if (a != b) fail(l.file + ": " + what + " differs from " + first.file + ": the shards are not of one run");
  };
  std::vector<std::string> hosts, cpu, from;
  std::string date = first.date;
  double collect = 0.0;
  long long runs_per_planner = 0;
  for (const OmplLog& l : logs) {
    same(l, l.version, first.version, "the version line");
    same(l, unsharded(l.setup), unsharded(first.setup), "the setup block");
    same(l, l.seed, first.seed, "the seed line");
    same(l, l.time_limit, first.time_limit, "the time limit");
    same(l, l.memory, first.memory, "the memory limit");
    same(l, l.enums, first.enums, "the enum types");
    if (l.planners.size() != first.planners.size()) fail(l.file + ": the planners differ from " + first.file);
    for (std::size_t p = 0; p < l.planners.size(); ++p) {
      same(l, l.planners[p].name, first.planners[p].name, "planner " + std::to_string(p));
      same(l, l.planners[p].common, first.planners[p].common, "the common properties of " + l.planners[p].name);
      same(l, l.planners[p].properties, first.planners[p].properties, "the properties of " + l.planners[p].name);
    }
    if (std::find(hosts.begin(), hosts.end(), l.host) == hosts.end()) hosts.push_back(l.host);
    for (const std::string& line : l.cpu)
      if (std::find(cpu.begin(), cpu.end(), line) == cpu.end()) cpu.push_back(line);
    date = std::min(date, l.date);
    collect += l.collect_s;
    runs_per_planner += l.runs_per_planner;
    from.push_back(std::to_string(l.shard.first) + "/" + std::to_string(l.shard.second));
  }
  std::string host;
  for (const std::string& h : hosts) host += (host.empty() ? "" : ",") + h;  // the statistics script reads one word
  std::ostringstream os;
  os << first.version << "\nExperiment " << first.experiment << "\nRunning on " << host << "\nStarting at " << date
     << "\n<<<|\n";
  for (const std::string& line : unsharded(first.setup)) os << line << "\n";
  os << "merged from shards " << joinNames(from, " and ") << "\n|>>>\n<<<|\n";
  for (const std::string& line : cpu) os << line << "\n";
  os << "|>>>\n"
     << first.seed << "\n"
     << first.time_limit << "\n"
     << first.memory << "\n"
     << runs_per_planner << " runs per planner\n"
     << collect << " seconds spent to collect the data\n"
     << first.enums.size() << " enum types\n";
  for (const std::string& e : first.enums) os << e << "\n";
  os << first.planners.size() << " planners\n";
  for (std::size_t p = 0; p < first.planners.size(); ++p) {
    const OmplPlanner& pl = first.planners[p];
    const auto query_column = std::find(pl.properties.begin(), pl.properties.end(), "query INTEGER");
    // Runs ordered by query (the order of an unsharded run); a query in two shards is an error.
    std::vector<std::pair<long long, std::string>> runs;
    std::map<long long, std::string> owner;
    for (const OmplLog& l : logs) {
      for (const std::string& values : l.planners[p].runs) {
        long long q = static_cast<long long>(runs.size());
        if (query_column != pl.properties.end()) {
          const std::string v = field(values, static_cast<std::size_t>(query_column - pl.properties.begin()));
          if (!digits(v, 12)) fail(l.file + ": planner " + pl.name + ": query '" + v + "' is not an integer");
          q = std::stoll(v);
          if (owner.count(q)) fail(l.file + ": planner " + pl.name + ": query " + v + " is also in " + owner.at(q));
          owner[q] = l.file;
        }
        runs.emplace_back(q, values);
      }
    }
    std::stable_sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    os << pl.name << "\n" << pl.common.size() << " common properties\n";
    for (const std::string& c : pl.common) os << c << "\n";
    os << pl.properties.size() << " properties for each run\n";
    for (const std::string& prop : pl.properties) os << prop << "\n";
    os << runs.size() << " runs\n";
    for (const auto& [q, values] : runs) os << values << "\n";
    os << ".\n";
  }
  return os.str();
}

}  // namespace

int benchMerge(const MergeOptions& opt, const std::string& robots_dir) {
  try {
    if (opt.json_file.empty() && opt.ompl_log_dir.empty()) fail("nothing to write: give --json F and/or --ompl-log DIR");
    std::vector<std::string> json_inputs, log_inputs;
    for (const std::string& in : opt.inputs) {
      std::error_code ec;
      if (fs::is_directory(in, ec)) {
        std::vector<std::string> files;
        for (const auto& e : fs::directory_iterator(in, ec))
          if (e.path().extension() == ".log") files.push_back(e.path().string());
        if (ec) fail(in + ": cannot list the directory: " + ec.message());
        if (files.empty()) fail(in + ": a directory without OMPL logs (*.log)");
        std::sort(files.begin(), files.end());
        log_inputs.insert(log_inputs.end(), files.begin(), files.end());
      } else if (!fs::exists(in, ec)) {
        fail(in + ": no such file or directory");
      } else if (fs::path(in).extension() == ".log") {
        log_inputs.push_back(in);
      } else {
        json_inputs.push_back(in);
      }
    }
    if (!json_inputs.empty() && opt.json_file.empty())
      fail(json_inputs.front() + ": JSON results among the inputs but no --json output to merge them into");
    if (!log_inputs.empty() && opt.ompl_log_dir.empty())
      fail(log_inputs.front() + ": OMPL logs among the inputs but no --ompl-log output directory to merge them into");
    if (!opt.json_file.empty() && json_inputs.empty()) fail("--json: no JSON results (from bench platforms --json) among the inputs");
    if (!opt.ompl_log_dir.empty() && log_inputs.empty()) fail("--ompl-log: no OMPL logs among the inputs");

    // Read and check everything before writing anything.
    nlohmann::json merged;
    if (!json_inputs.empty()) {
      std::vector<JsonShard> shards;
      for (const std::string& f : json_inputs) shards.push_back(readJsonShard(f));
      merged = mergeJson(std::move(shards));
    }
    std::vector<std::pair<std::string, std::string>> logs_out;  // experiment, text
    if (!log_inputs.empty()) {
      std::map<std::string, std::vector<OmplLog>> experiments;
      std::vector<std::string> order;
      for (const std::string& f : log_inputs) {
        OmplLog log = readOmplLog(f);
        if (!experiments.count(log.experiment)) order.push_back(log.experiment);
        experiments[log.experiment].push_back(std::move(log));
      }
      for (const std::string& e : order) logs_out.emplace_back(e, mergeOmpl(std::move(experiments[e])));
    }

    if (!merged.is_null()) {
      const auto paper = JsonReader::parseFile((fs::path(robots_dir) / "queries" / "paper_results.json").string());
      printPlatformsReport(merged, paper, ", merged from " + std::to_string(json_inputs.size()) + " shards", std::cout);
      std::string error;
      if (!writeTextFile(opt.json_file, merged.dump(1) + "\n", error)) fail(error);
      std::cerr << "wrote " << opt.json_file << " (" << json_inputs.size() << " shards)\n";
    }
    if (!logs_out.empty()) {
      std::error_code ec;
      fs::create_directories(opt.ompl_log_dir, ec);
      for (const auto& [experiment, text] : logs_out) {
        std::string error;
        if (!writeTextFile((fs::path(opt.ompl_log_dir) / (experiment + ".log")).string(), text, error)) fail(error);
      }
      std::cerr << "wrote " << logs_out.size() << " merged OMPL benchmark logs to " << opt.ompl_log_dir << "\n";
    }
  } catch (const MergeError& e) {
    std::cerr << "duet: bench merge: " << e.message << "\n";
    return kExitBadInput;
  } catch (const nlohmann::json::exception& e) {  // a shape the checks above missed: still an error, not a crash
    std::cerr << "duet: bench merge: malformed input: " << e.what() << "\n";
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace duet::cli
