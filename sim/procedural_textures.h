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

// Surface detail (GarageOptions::surface_detail). Decals are drawn in the texture's top
// `band` share of rows where the quad they go on is wider than tall.
// A number plate: light plate, dark rim, seven dark glyphs.
cv::Mat PlateTexture(Rng& rng, int size, double band);
// A lamp cluster (head or tail light): a dark housing with bright segments.
cv::Mat LightClusterTexture(Rng& rng, int size, double band, double level);
// A wheel seen from the side: tyre, rim, spokes and hub.
cv::Mat WheelRimTexture(Rng& rng, int size);
// Car glass with the ceiling lamps mirrored in it: bright bars on dark glass, and a streak.
cv::Mat CarGlassTexture(Rng& rng, int size);
// A painted bay number: white glyphs on a dark painted box.
cv::Mat BayNumberTexture(Rng& rng, int size, double band, const std::string& text);
// A cable tray seen from below: rails, rungs and bundled cables.
cv::Mat CableTrayTexture(Rng& rng, int size);
// Tyre marks over a floor texture: soft dark arcs where cars turn into their bays.
cv::Mat WithTyreMarks(Rng& rng, const cv::Mat& floor);

}  // namespace mfvins::sim
