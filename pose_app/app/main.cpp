// pose_app: 6D object pose estimation after Michel et al. (CVPR 2017), on gmopt.
//
//   pose_app eval-results --dataset DIR --results FILE.csv [--report FILE.json] [--method NAME]
//       scores a BOP results CSV against the dataset's ground truth (ADD, ADI for symmetric objects, < 0.1 d)

#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <string>

#include "pose/bop.hpp"
#include "pose/evaluation.hpp"
#include "pose/results.hpp"

int main(int argc, char** argv) {
  CLI::App app{"pose_app: 6D object pose estimation with global hypothesis generation (Michel et al. 2017)"};
  app.require_subcommand(1);

  std::string dataset_dir, results_path, report_path, method = "results";
  CLI::App* eval = app.add_subcommand("eval-results", "score a BOP results CSV against the ground truth");
  eval->add_option("--dataset", dataset_dir, "BOP dataset directory (camera.json, models/, test/)")->required();
  eval->add_option("--results", results_path, "results CSV (scene_id,im_id,obj_id,score,R,t,time)")->required();
  eval->add_option("--report", report_path, "write a JSON report here");
  eval->add_option("--method", method, "method name for the table header");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*eval) {
      const pose::Dataset dataset = pose::load_dataset(dataset_dir);
      const auto estimates = pose::read_results_csv(results_path);
      const pose::EvaluationReport report = pose::evaluate(dataset, estimates);
      std::cout << pose::format_recall_table(report, method + " (ADD/ADI)");
      if (!report_path.empty()) pose::write_report_json(report_path, report);
    }
  } catch (const std::exception& e) {
    std::cerr << "pose_app: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
