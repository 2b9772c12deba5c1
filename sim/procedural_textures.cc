#include "sim/procedural_textures.h"

#include <cmath>
#include <functional>
#include <opencv2/imgproc.hpp>

namespace mfvins::sim {
namespace {

// Tileable multi-octave value noise in [-1, 1]: random lattices upsampled with wrap-around.
cv::Mat TileableNoise(Rng& rng, int size, int octaves, int base_cells) {
  cv::Mat acc = cv::Mat::zeros(size, size, CV_32F);
  double amp = 1.0, total = 0.0;
  std::uniform_real_distribution<float> uni(-1.0f, 1.0f);
  for (int o = 0, cells = base_cells; o < octaves && cells <= size; ++o, cells *= 2) {
    cv::Mat lattice(cells, cells, CV_32F);
    for (int i = 0; i < cells * cells; ++i) lattice.at<float>(i) = uni(rng);
    // Pad by wrapping so the upsampled field tiles seamlessly.
    cv::Mat padded;
    cv::copyMakeBorder(lattice, padded, 1, 2, 1, 2, cv::BORDER_WRAP);
    cv::Mat up;
    const int scale = size / cells;
    cv::resize(padded, up, cv::Size(padded.cols * scale, padded.rows * scale), 0, 0,
               cv::INTER_CUBIC);
    acc += amp * up(cv::Rect(scale + scale / 2, scale + scale / 2, size, size));
    total += amp;
    amp *= 0.55;
  }
  return acc / total;
}

cv::Mat ToU8(const cv::Mat& f) {
  cv::Mat out;
  f.convertTo(out, CV_8U, 255.0);
  return out;
}

// Draws with wrap-around: each shape is drawn at its position and shifted by +-size.
void DrawWrapped(cv::Mat& img, const std::function<void(cv::Mat&, cv::Point)>& draw) {
  for (int dy : {-img.rows, 0, img.rows})
    for (int dx : {-img.cols, 0, img.cols}) draw(img, cv::Point(dx, dy));
}

}  // namespace

Rng StreamFor(uint64_t seed, const std::string& kind, uint64_t index) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a over the kind, mixed with seed and index
  for (char c : kind) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  std::seed_seq seq{static_cast<uint32_t>(seed),  static_cast<uint32_t>(seed >> 32),
                    static_cast<uint32_t>(h),     static_cast<uint32_t>(h >> 32),
                    static_cast<uint32_t>(index), static_cast<uint32_t>(index >> 32)};
  return Rng(seq);
}

cv::Mat ConcreteTexture(Rng& rng, int size, double base, double contrast) {
  cv::Mat f = TileableNoise(rng, size, 5, 4) * contrast + base;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  // Stains: soft dark blotches.
  cv::Mat stains = cv::Mat::zeros(size, size, CV_32F);
  for (int i = 0; i < 6; ++i) {
    const cv::Point c(uni(rng) * size, uni(rng) * size);
    const cv::Size ax(10 + uni(rng) * size / 8, 6 + uni(rng) * size / 10);
    const double ang = uni(rng) * 180, depth = 0.05 + 0.1 * uni(rng);
    DrawWrapped(stains, [&](cv::Mat& m, cv::Point o) {
      cv::ellipse(m, c + o, ax, ang, 0, 360, cv::Scalar(depth), -1, cv::LINE_AA);
    });
  }
  cv::GaussianBlur(stains, stains, cv::Size(0, 0), 4.0);
  f -= stains;
  // Speckles and small chips: sharp corners at every scale a tracker sees.
  for (int i = 0; i < size * size / 180; ++i) {
    const cv::Point p(uni(rng) * size, uni(rng) * size);
    const double v = uni(rng) < 0.5 ? base - 0.25 : base + 0.25;
    const int r = uni(rng) < 0.8 ? 1 : 2;
    cv::rectangle(f, p, p + cv::Point(r, r), cv::Scalar(v), -1);
  }
  // Cracks: thin dark polylines.
  for (int i = 0; i < 3; ++i) {
    cv::Point p(uni(rng) * size, uni(rng) * size);
    double dir = uni(rng) * 2 * M_PI;
    for (int s = 0; s < 12; ++s) {
      dir += (uni(rng) - 0.5) * 1.2;
      const cv::Point q = p + cv::Point(std::cos(dir) * size / 30, std::sin(dir) * size / 30);
      DrawWrapped(f, [&](cv::Mat& m, cv::Point o) {
        cv::line(m, p + o, q + o, cv::Scalar(base - 0.2), 1, cv::LINE_AA);
      });
      p = cv::Point((q.x + size) % size, (q.y + size) % size);
    }
  }
  cv::Mat out;
  cv::min(cv::max(f, 0.0), 1.0, out);
  return ToU8(out);
}

cv::Mat BoardFormCeilingTexture(Rng& rng, int size) {
  cv::Mat f = TileableNoise(rng, size, 4, 4) * 0.06 + 0.62;
  // Formwork board joints every 1/8 of the tile, plus tie holes.
  for (int k = 0; k < 8; ++k) {
    const int y = k * size / 8;
    cv::line(f, cv::Point(0, y), cv::Point(size, y), cv::Scalar(0.45), 1);
  }
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int k = 0; k < 8; ++k) {
    for (int j = 0; j < 4; ++j) {
      const cv::Point c((j + 0.5) * size / 4 + (uni(rng) - 0.5) * 6, (k + 0.5) * size / 8);
      cv::circle(f, c, 2, cv::Scalar(0.3), -1, cv::LINE_AA);
    }
  }
  return ToU8(f);
}

cv::Mat PaintTexture(Rng& rng, int size, double level) {
  cv::Mat f = TileableNoise(rng, size, 3, 4) * 0.03 + level;
  return ToU8(f);
}

cv::Mat PlainTexture(int size, double level) {
  return cv::Mat(size, size, CV_8U, cv::Scalar(std::round(level * 255.0)));
}

cv::Mat WallTileTexture(Rng& rng, int size, int tiles) {
  cv::Mat f(size, size, CV_32F);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int step = size / tiles;
  for (int ty = 0; ty < tiles; ++ty) {
    for (int tx = 0; tx < tiles; ++tx) {
      const double v = 0.55 + 0.25 * uni(rng);
      f(cv::Rect(tx * step, ty * step, step, step)).setTo(v);
    }
  }
  cv::Mat noise = TileableNoise(rng, size, 3, 8) * 0.03;
  f += noise;
  for (int k = 0; k < tiles; ++k) {
    cv::line(f, cv::Point(k * step, 0), cv::Point(k * step, size), cv::Scalar(0.25), 2);
    cv::line(f, cv::Point(0, k * step), cv::Point(size, k * step), cv::Scalar(0.25), 2);
  }
  return ToU8(f);
}

cv::Mat PosterTexture(Rng& rng, int size) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  cv::Mat f(size, size, CV_32F, cv::Scalar(0.2 + 0.6 * uni(rng)));
  for (int i = 0; i < 14; ++i) {
    const cv::Point p(uni(rng) * size, uni(rng) * size);
    const cv::Point q =
        p + cv::Point(size / 12 + uni(rng) * size / 3, size / 12 + uni(rng) * size / 3);
    const cv::Scalar v(uni(rng));
    if (uni(rng) < 0.5)
      cv::rectangle(f, p, q, v, -1);
    else
      cv::circle(f, p, size / 16 + uni(rng) * size / 6, v, -1, cv::LINE_AA);
  }
  // Text-like rows of glyphs.
  const int rows = 3 + static_cast<int>(uni(rng) * 3);
  for (int r = 0; r < rows; ++r) {
    std::string line;
    for (int k = 0; k < 8; ++k) line += static_cast<char>('A' + static_cast<int>(uni(rng) * 26));
    const double v = uni(rng) < 0.5 ? 0.05 : 0.95;
    cv::putText(f, line, cv::Point(size / 16, size * (r + 1) / (rows + 2) + size / 8),
                cv::FONT_HERSHEY_SIMPLEX, size / 300.0, cv::Scalar(v), std::max(1, size / 170),
                cv::LINE_AA);
  }
  cv::rectangle(f, cv::Point(0, 0), cv::Point(size - 1, size - 1), cv::Scalar(0.05), size / 40);
  return ToU8(f);
}

cv::Mat HazardStripeTexture(Rng& rng, int size) {
  cv::Mat f(size, size, CV_32F);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) f.at<float>(y, x) = ((x + y) / (size / 4)) % 2 ? 0.85f : 0.12f;
  f += TileableNoise(rng, size, 3, 4) * 0.04;
  return ToU8(f);
}

cv::Mat SignTexture(Rng& rng, int size, const std::string& text) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const bool dark = uni(rng) < 0.5;
  cv::Mat f(size, size, CV_32F, cv::Scalar(dark ? 0.12 : 0.9));
  cv::rectangle(f, cv::Point(size / 20, size / 20), cv::Point(size - size / 20, size - size / 20),
                cv::Scalar(dark ? 0.9 : 0.1), std::max(2, size / 40));
  const double scale = size / (40.0 * std::max<size_t>(2, text.size()));
  int baseline = 0;
  const cv::Size ts =
      cv::getTextSize(text, cv::FONT_HERSHEY_DUPLEX, scale, std::max(1, size / 60), &baseline);
  cv::putText(f, text, cv::Point((size - ts.width) / 2, (size + ts.height) / 2),
              cv::FONT_HERSHEY_DUPLEX, scale, cv::Scalar(dark ? 0.95 : 0.05),
              std::max(1, size / 60), cv::LINE_AA);
  return ToU8(f);
}

cv::Mat CarPaintTexture(Rng& rng, int size, double level) {
  cv::Mat f = TileableNoise(rng, size, 3, 4) * 0.04 + level;
  // Panel gaps and a badge: a few crisp lines.
  cv::line(f, cv::Point(size / 3, 0), cv::Point(size / 3, size), cv::Scalar(level * 0.4), 2);
  cv::line(f, cv::Point(2 * size / 3, 0), cv::Point(2 * size / 3, size), cv::Scalar(level * 0.4),
           2);
  cv::rectangle(f, cv::Point(size / 2 - 8, size / 2 - 4), cv::Point(size / 2 + 8, size / 2 + 4),
                cv::Scalar(std::min(1.0, level + 0.4)), -1);
  return ToU8(f);
}

cv::Mat CarWindowTexture(Rng& rng, int size) {
  cv::Mat f = TileableNoise(rng, size, 3, 2) * 0.05 + 0.12;
  // Reflections: a bright diagonal streak.
  cv::line(f, cv::Point(0, size / 3), cv::Point(size, 0), cv::Scalar(0.45), size / 16, cv::LINE_AA);
  cv::line(f, cv::Point(0, size), cv::Point(size, size / 2), cv::Scalar(0.3), size / 30,
           cv::LINE_AA);
  return ToU8(f);
}

cv::Mat ClothingTexture(Rng& rng, int size) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  cv::Mat f(size, size, CV_32F, cv::Scalar(0.15 + 0.6 * uni(rng)));
  const int stripes = 3 + static_cast<int>(uni(rng) * 5);
  for (int k = 0; k < stripes; ++k) {
    const int y = static_cast<int>(uni(rng) * size);
    cv::rectangle(f, cv::Point(0, y), cv::Point(size, y + size / 20), cv::Scalar(uni(rng)), -1);
  }
  f += TileableNoise(rng, size, 3, 4) * 0.05;
  return ToU8(f);
}

cv::Mat PlateTexture(Rng& rng, int size, double band) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int h = std::max(8, static_cast<int>(std::round(band * size)));
  cv::Mat f(size, size, CV_32F, cv::Scalar(0.5));
  cv::Mat plate = f(cv::Rect(0, 0, size, h));
  plate.setTo(0.88);
  cv::rectangle(plate, cv::Point(0, 0), cv::Point(size - 1, h - 1), cv::Scalar(0.08),
                std::max(1, h / 10));
  std::string text;
  for (int k = 0; k < 7; ++k) {
    text += k == 2 || k == 3 ? static_cast<char>('0' + static_cast<int>(uni(rng) * 10))
                             : static_cast<char>('A' + static_cast<int>(uni(rng) * 26));
  }
  int baseline = 0;
  const double scale = 0.7 * h / 22.0;
  const cv::Size ts = cv::getTextSize(text, cv::FONT_HERSHEY_DUPLEX, scale, 1, &baseline);
  cv::putText(plate, text, cv::Point((size - ts.width) / 2, (h + ts.height) / 2),
              cv::FONT_HERSHEY_DUPLEX, scale, cv::Scalar(0.06), std::max(1, h / 14), cv::LINE_AA);
  return ToU8(f);
}

cv::Mat LightClusterTexture(Rng& rng, int size, double band, double level) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int h = std::max(8, static_cast<int>(std::round(band * size)));
  cv::Mat f(size, size, CV_32F, cv::Scalar(0.1));
  cv::Mat lamp = f(cv::Rect(0, 0, size, h));
  const int segments = 2 + static_cast<int>(uni(rng) * 3);
  const int w = size / segments;
  for (int k = 0; k < segments; ++k) {
    const cv::Rect r(k * w + w / 8, h / 5, w - w / 4, h - 2 * (h / 5));
    cv::rectangle(lamp, r, cv::Scalar(level * (0.75 + 0.25 * uni(rng))), -1);
  }
  return ToU8(f);
}

cv::Mat WheelRimTexture(Rng& rng, int size) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  cv::Mat f(size, size, CV_32F, cv::Scalar(0.07));
  const cv::Point c(size / 2, size / 2);
  const int rim = static_cast<int>(size * (0.3 + 0.05 * uni(rng)));
  cv::circle(f, c, rim, cv::Scalar(0.55 + 0.2 * uni(rng)), -1, cv::LINE_AA);
  const int spokes = 5 + static_cast<int>(uni(rng) * 3);
  const double phase = uni(rng) * 2 * M_PI;
  for (int k = 0; k < spokes; ++k) {
    // The dark openings between the spokes.
    const double a = phase + 2 * M_PI * (k + 0.5) / spokes;
    const cv::Point p = c + cv::Point(static_cast<int>(0.62 * rim * std::cos(a)),
                                      static_cast<int>(0.62 * rim * std::sin(a)));
    cv::circle(f, p, std::max(2, rim / 5), cv::Scalar(0.12), -1, cv::LINE_AA);
  }
  cv::circle(f, c, std::max(2, rim / 5), cv::Scalar(0.3), -1, cv::LINE_AA);
  f += TileableNoise(rng, size, 3, 4) * 0.02;
  return ToU8(f);
}

cv::Mat CarGlassTexture(Rng& rng, int size) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  cv::Mat f = TileableNoise(rng, size, 3, 2) * 0.05 + 0.12;
  // The lamps above, mirrored: short bright bars in rows, as the fixtures run in rows.
  const int bars = 2 + static_cast<int>(uni(rng) * 3);
  for (int k = 0; k < bars; ++k) {
    const cv::Point p(static_cast<int>(uni(rng) * size * 0.8),
                      static_cast<int>(uni(rng) * size * 0.8));
    const cv::Point q = p + cv::Point(size / 8 + static_cast<int>(uni(rng) * size / 8), size / 40);
    cv::rectangle(f, p, q, cv::Scalar(0.75 + 0.2 * uni(rng)), -1, cv::LINE_AA);
  }
  cv::line(f, cv::Point(0, size / 3), cv::Point(size, 0), cv::Scalar(0.4), size / 16, cv::LINE_AA);
  return ToU8(f);
}

cv::Mat BayNumberTexture(Rng& rng, int size, double band, const std::string& text) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int h = std::max(8, static_cast<int>(std::round(band * size)));
  cv::Mat f(size, size, CV_32F, cv::Scalar(0.3));
  cv::Mat box = f(cv::Rect(0, 0, size, h));
  box += TileableNoise(rng, size, 3, 4)(cv::Rect(0, 0, size, h)) * 0.03;
  int baseline = 0;
  const double scale = 0.8 * h / 22.0;
  const int thick = std::max(1, h / 10);
  const cv::Size ts = cv::getTextSize(text, cv::FONT_HERSHEY_DUPLEX, scale, thick, &baseline);
  cv::putText(box, text, cv::Point((size - ts.width) / 2, (h + ts.height) / 2),
              cv::FONT_HERSHEY_DUPLEX, scale, cv::Scalar(0.9), thick, cv::LINE_AA);
  return ToU8(f);
}

cv::Mat CableTrayTexture(Rng& rng, int size) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  cv::Mat f(size, size, CV_32F, cv::Scalar(0.2));
  // Cables along u, in bundles of different greys.
  for (int y = size / 8; y < size - size / 8;) {
    const int w = 2 + static_cast<int>(uni(rng) * size / 20);
    cv::rectangle(f, cv::Point(0, y), cv::Point(size, y + w), cv::Scalar(0.1 + 0.5 * uni(rng)), -1);
    y += w + 1 + static_cast<int>(uni(rng) * 3);
  }
  // Rails on both sides, rungs across every eighth of the tile.
  cv::rectangle(f, cv::Point(0, 0), cv::Point(size, size / 10), cv::Scalar(0.7), -1);
  cv::rectangle(f, cv::Point(0, size - size / 10), cv::Point(size, size), cv::Scalar(0.7), -1);
  for (int k = 0; k < 2; ++k) {
    const int x = k * size / 2;
    cv::rectangle(f, cv::Point(x, 0), cv::Point(x + size / 40, size), cv::Scalar(0.65), -1);
  }
  // Cables along v (the tray's length where it is drawn with u across it).
  cv::Mat t;
  cv::transpose(f, t);
  return ToU8(t);
}

cv::Mat WithTyreMarks(Rng& rng, const cv::Mat& floor) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int size = floor.cols;
  cv::Mat marks = cv::Mat::zeros(size, size, CV_32F);
  for (int i = 0; i < 4; ++i) {
    // A pair of arcs, a car's track width apart, each a tyre's width.
    const cv::Point c(static_cast<int>(uni(rng) * size), static_cast<int>(uni(rng) * size));
    const int r = size / 3 + static_cast<int>(uni(rng) * size / 2);
    const double a0 = uni(rng) * 360, span = 30 + uni(rng) * 40;
    const double depth = 0.04 + 0.05 * uni(rng);
    for (int k : {0, 1}) {
      DrawWrapped(marks, [&](cv::Mat& m, cv::Point o) {
        cv::ellipse(m, c + o, cv::Size(r + k * size / 6, r + k * size / 6), 0, a0, a0 + span,
                    cv::Scalar(depth), std::max(2, size / 40), cv::LINE_AA);
      });
    }
  }
  cv::GaussianBlur(marks, marks, cv::Size(0, 0), 1.5);
  cv::Mat f;
  floor.convertTo(f, CV_32F, 1.0 / 255.0);
  f -= marks;
  cv::min(cv::max(f, 0.0), 1.0, f);
  return ToU8(f);
}

}  // namespace mfvins::sim
