#pragma once
// A bag of binary words (after Galvez-Lopez and Tardos' DBoW2, which Debian does not
// package): a vocabulary tree of k-medians clusters in Hamming space, `branching` children
// per node and up to `depth` levels, whose leaves are the words. Each word carries an
// inverse document frequency idf = log(N / n_w) from the N training images (n_w of them
// contain it); an image becomes a TF-IDF vector, L1-normalized, and two images score
//   s(a, b) = 1 - 0.5 |a - b|_1 = sum_w min(a_w, b_w)   in [0, 1].
//
// File format (little-endian): "MFVOC001", u32 branching, u32 depth, u32 nodes, u32 words,
// u32 training images, then per node 32 bytes of centre, i32 first child (-1: a leaf),
// u8 children, i32 word (-1: inner), f32 idf.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "mfvins/loop/brief.h"

namespace mfvins {

// Sparse, sorted by word, L1-normalized.
using BowVector = std::vector<std::pair<uint32_t, float>>;

double BowScore(const BowVector& a, const BowVector& b);

struct VocabularyOptions {
  int branching = 10;
  int depth = 5;
  int iterations = 10;  // k-medians passes per node
  uint32_t seed = 1;
};

class Vocabulary {
 public:
  // images[i]: the descriptors of training image i.
  static Vocabulary Train(const std::vector<std::vector<Descriptor>>& images,
                          const VocabularyOptions& options);
  // Throws std::runtime_error naming the file when it is missing or not a vocabulary.
  static Vocabulary Load(const std::string& path);
  void Save(const std::string& path) const;

  uint32_t WordOf(const Descriptor& d) const;
  BowVector Transform(const std::vector<Descriptor>& descriptors) const;

  size_t words() const { return words_; }
  size_t nodes() const { return nodes_.size(); }
  int branching() const { return branching_; }
  int depth() const { return depth_; }
  uint32_t training_images() const { return training_images_; }

 private:
  struct Node {
    Descriptor centre{0, 0, 0, 0};
    int32_t first_child = -1;
    uint8_t children = 0;
    int32_t word = -1;
    float idf = 0.0f;
  };
  std::vector<Node> nodes_;  // 0 is the root; children are contiguous
  std::vector<int32_t> word_node_;
  size_t words_ = 0;
  int branching_ = 10, depth_ = 5;
  uint32_t training_images_ = 0;
};

}  // namespace mfvins
