#include "apps/vocab_command.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "mfvins/frontend/feature_detector.h"
#include "mfvins/loop/brief.h"
#include "mfvins/loop/vocabulary.h"
#include "sim/simulation.h"

namespace mfvins::app {
namespace {

struct VocabTrainOptions {
  std::vector<std::string> scenarios;
  std::string out = "vocab/garage_k10_l5.mfvoc";
  std::string root = ".";
  double every = 1.0;  // [s] between rendered frames
  int corners = 400;   // per image
  VocabularyOptions vocabulary;
};

}  // namespace

void AddVocabCommand(CLI::App& app) {
  CLI::App* vocab = app.add_subcommand("vocab", "Bag-of-binary-words vocabulary for loop closure");
  vocab->require_subcommand(1);

  auto o = std::make_shared<VocabTrainOptions>();
  CLI::App* train = vocab->add_subcommand(
      "train", "Train a vocabulary on rendered images of garages that no scored scenario uses");
  train->add_option("--scenarios", o->scenarios, "Training scenario YAMLs (scenarios/training/)")
      ->required();
  train->add_option("--out", o->out, "Vocabulary file")->capture_default_str();
  train->add_option("--root", o->root, "Folder the scenarios' rig paths are relative to")
      ->capture_default_str();
  train->add_option("--every", o->every, "Seconds between rendered frames")->capture_default_str();
  train->add_option("--corners", o->corners, "FAST corners per image")->capture_default_str();
  train->add_option("--branching", o->vocabulary.branching, "Children per node")
      ->capture_default_str();
  train->add_option("--depth", o->vocabulary.depth, "Levels")->capture_default_str();
  train->add_option("--seed", o->vocabulary.seed, "Clustering seed")->capture_default_str();
  train->callback([o]() {
    const auto t0 = std::chrono::steady_clock::now();
    DetectorOptions d;
    const auto detector = MakeFeatureDetector(d);
    BriefExtractor brief;
    std::vector<std::vector<Descriptor>> images;
    size_t total = 0;
    for (const std::string& path : o->scenarios) {
      sim::SimulationOptions so;
      so.imu = false;
      sim::Simulation sim(sim::LoadScenario(path, o->root), so);
      int frames = 0;
      for (double t = 0.0; t <= sim.trajectory().duration(); t += o->every, ++frames) {
        for (const render::CameraFrame& f : sim.RenderFrame(t)) {
          std::vector<cv::Point2f> corners;
          detector->Detect(f.gray, cv::Mat(), {}, o->corners, &corners);
          std::vector<Vec2> px;
          for (const auto& c : corners) px.emplace_back(c.x, c.y);
          std::vector<bool> valid;
          const auto desc = brief.Describe(brief.Prepare(f.gray), px, &valid);
          std::vector<Descriptor> kept;
          for (size_t i = 0; i < desc.size(); ++i)
            if (valid[i]) kept.push_back(desc[i]);
          total += kept.size();
          images.push_back(std::move(kept));
        }
      }
      std::printf("%s (garage seed %llu): %d frames, %zu images so far, %zu descriptors\n",
                  sim.scenario().name.c_str(),
                  static_cast<unsigned long long>(sim.scenario().world.seed), frames, images.size(),
                  total);
      std::fflush(stdout);
    }
    const auto t1 = std::chrono::steady_clock::now();
    const Vocabulary v = Vocabulary::Train(images, o->vocabulary);
    const auto t2 = std::chrono::steady_clock::now();
    if (std::filesystem::path(o->out).has_parent_path())
      std::filesystem::create_directories(std::filesystem::path(o->out).parent_path());
    v.Save(o->out);
    std::printf(
        "vocabulary: branching %d, depth %d, %zu nodes, %zu words from %zu images (%zu "
        "descriptors); rendering %.1f s, clustering %.1f s -> %s (%.2f MB)\n",
        v.branching(), v.depth(), v.nodes(), v.words(), images.size(), total,
        std::chrono::duration<double>(t1 - t0).count(),
        std::chrono::duration<double>(t2 - t1).count(), o->out.c_str(),
        std::filesystem::file_size(o->out) / 1e6);
  });

  auto info_path = std::make_shared<std::string>("vocab/garage_k10_l5.mfvoc");
  CLI::App* info = vocab->add_subcommand("info", "Print what a vocabulary file holds");
  info->add_option("--vocabulary", *info_path, "Vocabulary file")->capture_default_str();
  info->callback([info_path]() {
    const Vocabulary v = Vocabulary::Load(*info_path);
    std::printf("%s: branching %d, depth %d, %zu nodes, %zu words, trained on %u images\n",
                info_path->c_str(), v.branching(), v.depth(), v.nodes(), v.words(),
                v.training_images());
  });
}

}  // namespace mfvins::app
