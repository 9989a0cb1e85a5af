// The duet command-line program: plan a query, run the demo, benchmarks, query generation (docs/cli.md).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "duet/kinematics/names.hpp"
#include "query.hpp"

#ifndef DUET_VIEWER_TEMPLATE
#define DUET_VIEWER_TEMPLATE ""
#endif

namespace {

/// The viewer template: $DUET_VIEWER_TEMPLATE, else the build-time path.
std::string viewerTemplate() {
  if (const char* env = std::getenv("DUET_VIEWER_TEMPLATE"); env && *env) return env;
  return DUET_VIEWER_TEMPLATE;
}

/// The robots directory: $DUET_ROBOTS_DIR, else the build-time path.
std::string robotsDir() {
  if (const char* env = std::getenv("DUET_ROBOTS_DIR"); env && *env) return env;
  return DUET_ROBOTS_DIR;
}

/// The subcommand words of the command line checked level by level before CLI11 parses it (CLI11 alone says
/// "A subcommand is required" or "arguments were not expected" for a typo). Returns "" or the error: the word,
/// the subcommands of its level and the nearest of them.
std::string checkSubcommands(CLI::App& app, int argc, char** argv) {
  CLI::App* level = &app;
  std::string path = "duet";
  for (int i = 1;; ++i) {
    const std::vector<CLI::App*> subs = level->get_subcommands([](CLI::App*) { return true; });
    if (subs.empty()) return "";
    std::vector<std::string> names;
    for (const CLI::App* sub : subs) names.push_back(sub->get_name());
    if (i >= argc) {
      if (level->get_require_subcommand_min() == 0) return "";
      return path + " needs a subcommand: " + duet::joinNames(names) + " (" + path + " --help)";
    }
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-') return "";  // options (--help, ...): CLI11's
    CLI::App* next = nullptr;
    for (CLI::App* sub : subs)
      if (sub->check_name(word)) next = sub;
    if (!next)
      return "'" + word + "' is not a subcommand of " + path + " (its subcommands are " + duet::joinNames(names, " and ") +
             ")" + duet::didYouMean(word, names);
    level = next;
    path += " " + word;
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace duet::cli;
  CLI::App app{"duet: coordinated bimanual motion planning under a hard relative-pose constraint"};
  app.require_subcommand(1);

  std::string query_file;
  PlanOptions plan_opt;
  auto* plan = app.add_subcommand("plan", "plan a query file into a verified trajectory");
  plan->add_option("query", query_file, "query JSON file (docs/cli.md)")->required();
  plan->add_option("--out", plan_opt.out_dir, "output directory")->capture_default_str();
  plan->add_flag("--view", plan_opt.view, "also write trajectory.html (the viewer)");
  std::string plan_format, csv_names = "urdf";
  plan->add_option("--format", plan_format, "also write this format: ros2 = trajectory_<arm>.ros2.yaml per arm (JointTrajectory)")
      ->check(CLI::IsMember({"ros2"}));
  auto* waypoint_rate =
      plan->add_option("--waypoint-rate", plan_opt.waypoint_rate, "Hz of the ROS 2 files' points (default: every control sample)")
          ->check(CLI::PositiveNumber);
  plan->add_option("--csv-names", csv_names, "joint names of the CSV header: urdf (left/<urdf joint>) or controller (the setup's)")
      ->check(CLI::IsMember({"urdf", "controller"}))
      ->capture_default_str();

  std::string demo_out = "out";
  auto* demo = app.add_subcommand("demo", "tray transport with two Kinova Gen3 across spheres (writes the viewer)");
  demo->add_option("--out", demo_out, "output directory")->capture_default_str();

  auto* bench = app.add_subcommand("bench", "benchmarks");
  bench->require_subcommand(1);
  IiwaBenchOptions iiwa;
  auto* b_iiwa = bench->add_subcommand("iiwa-shelves", "the paper's Table I: 3 queries x seeds");
  b_iiwa->add_option("--seeds", iiwa.seeds, "seeds per query")->capture_default_str()->check(CLI::PositiveNumber);
  b_iiwa->add_option("--time-limit", iiwa.time_limit, "planning time limit [s]")->capture_default_str();
  b_iiwa->add_flag("--quick", iiwa.quick, "3 seeds per query");
  b_iiwa->add_option("--json", iiwa.json_file, "write the results as JSON");
  b_iiwa->add_option("--clearance", iiwa.clearance, "m every configuration of the motion keeps (default 0: no contact, proven between samples)")
      ->check(CLI::Range(0.0, 0.05));
  b_iiwa->add_option("--trajectories", iiwa.trajectories_dir, "write the CSV of every verified run into this directory");
  b_iiwa->add_option("--min-success", iiwa.min_success, "exit 1 below this success rate (0..1)")->check(CLI::Range(0.0, 1.0));
  b_iiwa->add_flag("--route-search,!--no-route-search", iiwa.route_search,
                   "route search before shortcutting (default on: the lengths compared with IK-GCS)");
  std::string iiwa_cost = "arm_angle";
  b_iiwa->add_option("--cost", iiwa_cost, "length minimised by route search and shortcutting")
      ->check(CLI::IsMember({"arm_angle", "c_space"}))
      ->capture_default_str();

  PlatformBenchOptions plat;
  std::string shard;
  auto* b_plat = bench->add_subcommand("platforms", "the paper's Table II: Gen3 and UR5 x scenes x constraints");
  b_plat->add_flag("--quick", plat.quick, "3 queries per cell");
  b_plat->add_option("--threads", plat.threads, "queries in parallel")->capture_default_str()->check(CLI::PositiveNumber);
  b_plat->add_option("--shard", shard, "i/n: every n-th query starting at i");
  b_plat->add_option("--time-limit", plat.time_limit, "planning time limit per query [s]")->capture_default_str();
  bool ends_poses = false, ends_configurations = false, ends_configuration_to_pose = false;
  auto* f_poses = b_plat->add_flag("--from-poses", ends_poses, "plan between the recorded leader tool poses (default)");
  auto* f_configurations =
      b_plat->add_flag("--from-configurations", ends_configurations, "plan between the recorded configurations");
  auto* f_c2p = b_plat->add_flag("--configuration-to-pose", ends_configuration_to_pose,
                                 "plan from the recorded start configuration to the recorded goal pose (a controller's case)");
  f_poses->excludes(f_configurations)->excludes(f_c2p);
  f_configurations->excludes(f_c2p);
  b_plat->add_option("--preimages", plat.preimages, "preimages per pose endpoint")->capture_default_str();
  b_plat->add_option("--json", plat.json_file, "write the results as JSON");
  b_plat->add_option("--queries", plat.queries_file, "query set (default robots/queries/platforms.json)");
  b_plat->add_option("--only", plat.only, "only cells whose 'platform/scene/constraint' contains this (a comma-separated list: any of them)");
  b_plat->add_option("--min-success", plat.min_success, "exit 1 below this overall PSR (0..1)")->check(CLI::Range(0.0, 1.0));
  b_plat->add_option("--min-cell-success", plat.min_cell_success, "exit 1 if any cell's duet PSR is below this (0..1)")
      ->check(CLI::Range(0.0, 1.0));
  b_plat->add_flag("--baseline", plat.baseline, "also run the paper's naive baseline (leader alone, follower by IK)");
  b_plat->add_flag("--ablation", plat.ablation, "also run duet with simplification off (one more row per cell)");
  b_plat->add_flag("--no-simplify", plat.no_simplify, "simplification off for every row");
  b_plat->add_flag("--route-search", plat.route_search,
                   "route search in duet's pipeline (C-space cost; the naive baseline keeps the paper's pipeline)");
  b_plat->add_flag("--no-component-check", plat.no_component_check,
                   "search even where the start and goal are proven disconnected (to test the proof against a search)");
  b_plat->add_flag("--deterministic", plat.deterministic,
                   "no wall-clock budget for shortcutting: results independent of load and thread count");
  b_plat->add_option("--clearance", plat.clearance, "m every configuration of the motion keeps (default 0: no contact, proven between samples)")
      ->check(CLI::Range(0.0, 0.05));
  b_plat->add_option("--trajectories", plat.trajectories_dir, "write the CSV of every verified duet run into this directory");
  b_plat->add_option("--ompl-log", plat.ompl_log_dir, "write OMPL benchmark logs, one per cell, into this directory");

  MergeOptions merge;
  auto* b_merge = bench->add_subcommand("merge", "merge the --json files and --ompl-log directories of the shards of one platforms run");
  b_merge->add_option("inputs", merge.inputs, "shard outputs: JSON files, OMPL log directories or .log files")->required();
  b_merge->add_option("--json", merge.json_file, "write the merged JSON results here");
  b_merge->add_option("--ompl-log", merge.ompl_log_dir, "write the merged OMPL logs into this directory");

  GenQueriesOptions gen;
  auto* g = app.add_subcommand("gen-queries", "generate robots/queries/platforms.json (fixed seed)");
  g->add_option("--seed", gen.seed, "generator seed")->capture_default_str();
  g->add_option("--out", gen.out_file, "output file (default robots/queries/platforms.json)");
  g->add_option("--none-count", gen.none_count, "queries per obstacle-free cell")->capture_default_str();
  g->add_option("--obstacle-count", gen.obstacle_count, "queries per obstacle cell")->capture_default_str();
  g->add_flag("--full-range", gen.full_range,
              "record configurations as drawn over the joints' full ranges (stress draw; default: as a controller "
              "reads them, bounded revolute joints in [-pi, pi] where the limits allow)");

  if (const std::string error = checkSubcommands(app, argc, argv); !error.empty()) {
    std::cerr << "duet: " << error << "\n";
    return kExitBadInput;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  const std::string robots = robotsDir();
  if (plan->parsed()) {
    plan_opt.ros2 = plan_format == "ros2";
    if (waypoint_rate->count() > 0 && !plan_opt.ros2) {
      std::cerr << "duet: --waypoint-rate: applies to the ROS 2 files only; add --format ros2 (value '" << plan_opt.waypoint_rate << "')\n";
      return kExitBadInput;
    }
    plan_opt.csv_names = csv_names == "controller" ? duet::CsvNames::kController : duet::CsvNames::kUrdf;
    plan_opt.viewer_template = viewerTemplate();
    return runPlan(query_file, plan_opt, robots, std::cout, std::cerr);
  }
  if (demo->parsed()) {
    PlanOptions o;
    o.out_dir = demo_out;
    o.view = true;
    o.viewer_template = viewerTemplate();
    return runPlan((std::filesystem::path(robots) / "queries" / "demo_tray.json").string(), o, robots, std::cout,
                   std::cerr);
  }
  if (b_iiwa->parsed()) {
    if (iiwa.quick) iiwa.seeds = std::min(iiwa.seeds, 3);
    iiwa.cost = iiwa_cost == "c_space" ? duet::PathCost::kCSpace : duet::PathCost::kArmAngle;
    return benchIiwaShelves(iiwa, robots);
  }
  if (b_plat->parsed()) {
    if (!shard.empty()) {
      const auto slash = shard.find('/');
      try {
        if (slash == std::string::npos) throw std::invalid_argument(shard);
        plat.shard_index = std::stoi(shard.substr(0, slash));
        plat.shard_count = std::stoi(shard.substr(slash + 1));
      } catch (const std::exception&) {
        std::cerr << "duet: --shard: expected i/n, got '" << shard << "'\n";
        return kExitBadInput;
      }
      if (plat.shard_count < 1 || plat.shard_index < 0 || plat.shard_index >= plat.shard_count) {
        std::cerr << "duet: --shard: need 0 <= i < n, got '" << shard << "'\n";
        return kExitBadInput;
      }
    }
    if (ends_configurations) plat.ends = PlatformBenchOptions::Ends::kConfigurations;
    if (ends_configuration_to_pose) plat.ends = PlatformBenchOptions::Ends::kConfigurationToPose;
    return benchPlatforms(plat, robots);
  }
  if (b_merge->parsed()) return benchMerge(merge, robots);
  if (g->parsed()) return genQueries(gen, robots);
  return kExitBadInput;
}
