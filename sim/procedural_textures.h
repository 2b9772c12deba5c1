#pragma once
// Procedural grayscale textures for the parking garage. Each is a pure function of its
// RNG stream, so a seed always draws the same texture. They carry real corners (speckles,
// grout lines, glyphs, poster shapes) so FAST and KLT behave on them as on real images,
// except PlainTexture, which is deliberately featureless.

#include <cstdint>
#include <opencv2/core.hpp>
#include <random>
#include <string>

namespace mfvins::sim {

using Rng = std::mt19937_64;

// An independent stream for (seed, kind, index): one object's draws never shift another's.
Rng StreamFor(uint64_t seed, const std::string& kind, uint64_t index = 0);

cv::Mat ConcreteTexture(Rng& rng, int size, double base, double contrast);
cv::Mat BoardFormCeilingTexture(Rng& rng, int size);
cv::Mat PaintTexture(Rng& rng, int size, double level);
cv::Mat PlainTexture(int size, double level);
cv::Mat WallTileTexture(Rng& rng, int size, int tiles_per_side);
cv::Mat PosterTexture(Rng& rng, int size);
cv::Mat HazardStripeTexture(Rng& rng, int size);
cv::Mat SignTexture(Rng& rng, int size, const std::string& text);
cv::Mat CarPaintTexture(Rng& rng, int size, double level);
cv::Mat CarWindowTexture(Rng& rng, int size);
cv::Mat ClothingTexture(Rng& rng, int size);

}  // namespace mfvins::sim
