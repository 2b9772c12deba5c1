#include "mfvins/loop/vocabulary.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <stdexcept>

namespace mfvins {
namespace {

constexpr char kMagic[8] = {'M', 'F', 'V', 'O', 'C', '0', '0', '1'};

// Bitwise majority of the members: the Hamming-space median.
Descriptor Majority(const std::vector<const Descriptor*>& members) {
  std::array<int, 256> ones{};
  for (const Descriptor* d : members)
    for (int b = 0; b < 256; ++b) ones[b] += ((*d)[b >> 6] >> (b & 63)) & 1;
  Descriptor out{0, 0, 0, 0};
  for (int b = 0; b < 256; ++b)
    if (2 * ones[b] > static_cast<int>(members.size())) out[b >> 6] |= uint64_t{1} << (b & 63);
  return out;
}

// k-medians with k-means++ seeding; returns the centres and each member's cluster.
std::vector<Descriptor> Cluster(const std::vector<const Descriptor*>& members, int k, int passes,
                                std::mt19937& rng, std::vector<int>* assign) {
  const size_t n = members.size();
  std::vector<Descriptor> centres;
  centres.push_back(*members[rng() % n]);
  std::vector<double> d2(n);
  while (static_cast<int>(centres.size()) < k) {
    double total = 0;
    for (size_t i = 0; i < n; ++i) {
      int best = 257;
      for (const Descriptor& c : centres) best = std::min(best, Hamming(*members[i], c));
      d2[i] = static_cast<double>(best) * best;
      total += d2[i];
    }
    if (total <= 0) break;  // every member equals a centre
    double r = std::uniform_real_distribution<double>(0.0, total)(rng);
    size_t pick = 0;
    for (; pick + 1 < n && r >= d2[pick]; ++pick) r -= d2[pick];
    centres.push_back(*members[pick]);
  }
  assign->assign(n, -1);
  for (int pass = 0; pass < passes; ++pass) {
    bool changed = false;
    for (size_t i = 0; i < n; ++i) {
      int best = 257, arg = 0;
      for (size_t c = 0; c < centres.size(); ++c) {
        const int h = Hamming(*members[i], centres[c]);
        if (h < best) best = h, arg = static_cast<int>(c);
      }
      if ((*assign)[i] != arg) changed = true, (*assign)[i] = arg;
    }
    if (!changed) break;
    std::vector<std::vector<const Descriptor*>> groups(centres.size());
    for (size_t i = 0; i < n; ++i) groups[(*assign)[i]].push_back(members[i]);
    for (size_t c = 0; c < centres.size(); ++c)
      if (!groups[c].empty()) centres[c] = Majority(groups[c]);
  }
  return centres;
}

template <typename T>
void Put(std::ofstream& f, const T& v) {
  f.write(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
bool Get(std::ifstream& f, T* v) {
  return static_cast<bool>(f.read(reinterpret_cast<char*>(v), sizeof(T)));
}

}  // namespace

double BowScore(const BowVector& a, const BowVector& b) {
  double s = 0.0;
  auto i = a.begin(), j = b.begin();
  while (i != a.end() && j != b.end()) {
    if (i->first < j->first) {
      ++i;
    } else if (j->first < i->first) {
      ++j;
    } else {
      s += std::min(i->second, j->second);
      ++i, ++j;
    }
  }
  return s;
}

Vocabulary Vocabulary::Train(const std::vector<std::vector<Descriptor>>& images,
                             const VocabularyOptions& o) {
  if (o.branching < 2 || o.branching > 255 || o.depth < 1)
    throw std::invalid_argument("vocabulary: branching must be 2..255 and depth >= 1");
  Vocabulary v;
  v.branching_ = o.branching;
  v.depth_ = o.depth;
  v.training_images_ = static_cast<uint32_t>(images.size());
  std::mt19937 rng(o.seed);
  struct Job {
    int node, level;
    std::vector<const Descriptor*> members;
  };
  std::vector<Job> stack;
  Job root{0, 0, {}};
  for (const auto& img : images)
    for (const Descriptor& d : img) root.members.push_back(&d);
  if (root.members.empty()) throw std::invalid_argument("vocabulary: no training descriptors");
  v.nodes_.emplace_back();
  v.nodes_[0].centre = Majority(root.members);
  stack.push_back(std::move(root));
  while (!stack.empty()) {
    Job job = std::move(stack.back());
    stack.pop_back();
    if (job.level >= o.depth || static_cast<int>(job.members.size()) <= o.branching) {
      v.nodes_[job.node].word = static_cast<int32_t>(v.words_++);
      continue;
    }
    std::vector<int> assign;
    const std::vector<Descriptor> centres =
        Cluster(job.members, o.branching, o.iterations, rng, &assign);
    std::vector<std::vector<const Descriptor*>> groups(centres.size());
    for (size_t i = 0; i < job.members.size(); ++i) groups[assign[i]].push_back(job.members[i]);
    std::vector<size_t> used;
    for (size_t c = 0; c < centres.size(); ++c)
      if (!groups[c].empty()) used.push_back(c);
    if (used.size() < 2) {  // cannot split: identical descriptors
      v.nodes_[job.node].word = static_cast<int32_t>(v.words_++);
      continue;
    }
    const int first = static_cast<int>(v.nodes_.size());
    v.nodes_[job.node].first_child = first;
    v.nodes_[job.node].children = static_cast<uint8_t>(used.size());
    for (size_t u = 0; u < used.size(); ++u) {
      v.nodes_.emplace_back();
      v.nodes_.back().centre = centres[used[u]];
    }
    for (size_t u = 0; u < used.size(); ++u)
      stack.push_back({first + static_cast<int>(u), job.level + 1, std::move(groups[used[u]])});
  }
  v.word_node_.assign(v.words_, -1);
  for (size_t n = 0; n < v.nodes_.size(); ++n)
    if (v.nodes_[n].word >= 0) v.word_node_[v.nodes_[n].word] = static_cast<int32_t>(n);
  // idf from the images that contain each word.
  std::vector<int> contains(v.words_, 0);
  for (const auto& img : images) {
    std::set<uint32_t> seen;
    for (const Descriptor& d : img) seen.insert(v.WordOf(d));
    for (uint32_t w : seen) ++contains[w];
  }
  for (size_t w = 0; w < v.words_; ++w) {
    const double n = std::max(1, contains[w]);
    v.nodes_[v.word_node_[w]].idf = static_cast<float>(std::log(images.size() / n));
  }
  return v;
}

uint32_t Vocabulary::WordOf(const Descriptor& d) const {
  int n = 0;
  while (nodes_[n].first_child >= 0) {
    int best = 257, arg = nodes_[n].first_child;
    for (int c = 0; c < nodes_[n].children; ++c) {
      const int h = Hamming(d, nodes_[nodes_[n].first_child + c].centre);
      if (h < best) best = h, arg = nodes_[n].first_child + c;
    }
    n = arg;
  }
  return static_cast<uint32_t>(nodes_[n].word);
}

BowVector Vocabulary::Transform(const std::vector<Descriptor>& descriptors) const {
  std::map<uint32_t, int> counts;
  for (const Descriptor& d : descriptors) ++counts[WordOf(d)];
  BowVector v;
  double sum = 0;
  for (const auto& [w, c] : counts) {
    const double weight = static_cast<double>(c) / descriptors.size() * nodes_[word_node_[w]].idf;
    if (weight <= 0) continue;
    v.emplace_back(w, static_cast<float>(weight));
    sum += weight;
  }
  for (auto& [w, x] : v) x = static_cast<float>(x / sum);
  return v;
}

void Vocabulary::Save(const std::string& path) const {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot write the vocabulary");
  f.write(kMagic, sizeof(kMagic));
  Put(f, static_cast<uint32_t>(branching_));
  Put(f, static_cast<uint32_t>(depth_));
  Put(f, static_cast<uint32_t>(nodes_.size()));
  Put(f, static_cast<uint32_t>(words_));
  Put(f, training_images_);
  for (const Node& n : nodes_) {
    f.write(reinterpret_cast<const char*>(n.centre.data()), 32);
    Put(f, n.first_child);
    Put(f, n.children);
    Put(f, n.word);
    Put(f, n.idf);
  }
  if (!f) throw std::runtime_error(path + ": write failed");
}

Vocabulary Vocabulary::Load(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f)
    throw std::runtime_error(path +
                             ": cannot open the vocabulary (train one with `mfvins vocab train`)");
  char magic[8];
  if (!f.read(magic, 8) || std::memcmp(magic, kMagic, 8) != 0)
    throw std::runtime_error(path + ": not an MFVINS vocabulary (bad magic)");
  uint32_t branching, depth, nodes, words, images;
  if (!Get(f, &branching) || !Get(f, &depth) || !Get(f, &nodes) || !Get(f, &words) ||
      !Get(f, &images) || nodes == 0 || nodes > (1u << 26) || words > nodes)
    throw std::runtime_error(path + ": corrupt vocabulary header");
  Vocabulary v;
  v.branching_ = static_cast<int>(branching);
  v.depth_ = static_cast<int>(depth);
  v.training_images_ = images;
  v.words_ = words;
  v.nodes_.resize(nodes);
  v.word_node_.assign(words, -1);
  for (uint32_t i = 0; i < nodes; ++i) {
    Node& n = v.nodes_[i];
    if (!f.read(reinterpret_cast<char*>(n.centre.data()), 32) || !Get(f, &n.first_child) ||
        !Get(f, &n.children) || !Get(f, &n.word) || !Get(f, &n.idf))
      throw std::runtime_error(path + ": vocabulary truncated at node " + std::to_string(i) +
                               " of " + std::to_string(nodes));
    const bool bad_children =
        n.first_child >= 0 && (n.children == 0 || static_cast<uint32_t>(n.first_child) <= i ||
                               static_cast<uint64_t>(n.first_child) + n.children > nodes);
    const bool bad_word = (n.first_child < 0) != (n.word >= 0) ||
                          (n.word >= 0 && static_cast<uint32_t>(n.word) >= words);
    if (bad_children || bad_word || !std::isfinite(n.idf))
      throw std::runtime_error(path + ": corrupt vocabulary node " + std::to_string(i));
    if (n.word >= 0) v.word_node_[n.word] = static_cast<int32_t>(i);
  }
  for (int32_t n : v.word_node_)
    if (n < 0) throw std::runtime_error(path + ": corrupt vocabulary (a word has no leaf)");
  return v;
}

}  // namespace mfvins
