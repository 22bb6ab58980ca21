// pose_app: 6D object pose estimation after Michel et al. (CVPR 2017), on gmopt.
//
//   pose_app eval-results --dataset DIR --results FILE.csv [--report FILE.json] [--method NAME]
//       scores a BOP results CSV against the dataset's ground truth (ADD, ADI for symmetric objects, < 0.1 d)
//   pose_app synth --dataset SRC --out DIR --kind lmo-poses|random [--frames N] [--occlusion X] --seed S
//       writes a synthetic BOP dataset (see pose/synth.hpp)

#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <string>

#include "pose/bop.hpp"
#include "pose/evaluation.hpp"
#include "pose/results.hpp"
#include "pose/synth.hpp"

int main(int argc, char** argv) {
  CLI::App app{"pose_app: 6D object pose estimation with global hypothesis generation (Michel et al. 2017)"};
  app.require_subcommand(1);

  std::string dataset_dir, results_path, report_path, method = "results";
  CLI::App* eval = app.add_subcommand("eval-results", "score a BOP results CSV against the ground truth");
  eval->add_option("--dataset", dataset_dir, "BOP dataset directory (camera.json, models/, test/)")->required();
  eval->add_option("--results", results_path, "results CSV (scene_id,im_id,obj_id,score,R,t,time)")->required();
  eval->add_option("--report", report_path, "write a JSON report here");
  eval->add_option("--method", method, "method name for the table header");

  pose::SynthParams synth;
  CLI::App* syn = app.add_subcommand("synth", "write a synthetic BOP dataset from a source dataset's models and camera");
  syn->add_option("--dataset", synth.source, "source BOP dataset")->required();
  syn->add_option("--out", synth.out, "output directory")->required();
  syn->add_option("--kind", synth.kind, "lmo-poses (scene 2's ground-truth poses) or random")
      ->check(CLI::IsMember({"lmo-poses", "random"}));
  syn->add_option("--frames", synth.frames, "number of frames (0: all of scene 2 / 50)");
  syn->add_option("--occlusion", synth.occlusion, "random: fraction of each object to hide");
  syn->add_option("--seed", synth.seed, "random seed")->required();

  CLI11_PARSE(app, argc, argv);
  try {
    if (*syn) {
      const int n = pose::synthesize(synth, [](int done, int total) {
        const int width = 40, filled = total > 0 ? width * done / total : width;
        std::fprintf(stderr, "\rsynth [%s%s] %d/%d frames", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                     std::string(static_cast<std::size_t>(width - filled), ' ').c_str(), done, total);
        if (done == total) std::fprintf(stderr, "\n");
      });
      std::cout << "wrote " << n << " frames to " << synth.out << "\n";
    }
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
