#pragma once
// A procedural underground parking garage, fully determined by its options and seed:
// floor with lane and bay markings, board-formed ceiling with lamp fixtures, rows of
// pillars with hazard bands and signs, outer walls (tiled, postered, and deliberately
// plain stretches), an opening with a ramp, parked cars (body, cabin with windows,
// wheels), and moving pedestrians and a vehicle.
//
// Layout (metres, world z up, floor at z = 0): the garage spans [0, length] x [0, width].
// Two pillar rows run along x with perpendicular parking bays on both sides; driving
// lanes run between them and along the walls, cross aisles at both ends.

#include <cstdint>
#include <vector>

#include "renderer/scene.h"

namespace mfvins::sim {

struct GarageOptions {
  uint64_t seed = 1;
  double length = 64.0;         // along x
  double width = 40.0;          // along y
  double height = 2.8;          // floor to ceiling
  double pillar_spacing = 8.0;  // along x within a row
  double bay_occupancy = 0.6;   // probability that a bay holds a car
  int pedestrians = 2;
  bool moving_vehicle = true;
  double lamp_spacing = 6.0;
  float lamp_intensity = 1.25f;
  double plain_wall_fraction = 0.35;  // share of wall segments left textureless
  int texture_size = 512;
  // The surface detail of a real garage: number plates, head and tail lights, door handles,
  // wheel rims and lamps mirrored in the windows of the parked cars; pipes with sprinklers,
  // cable trays and lamp housings under the ceiling; tyre marks and painted bay numbers on the
  // floor; switch boxes on some pillars. Each from its own seeded stream, after everything
  // else, so that false is the world as it was, exactly. Off by default: measured on
  // driving_case1_smoke it does not lower the share of corners on outlines (26.9 -> 27.3 %)
  // and raises FAST's density further above the TUM VI frames' (36.6 -> 47.5 per 10,000 px;
  // docs/results.md, "Surface detail").
  bool surface_detail = false;
  // Noise seed (scenario.h, ApplyNoiseSeed): 0 keeps the walkers' start phases and the light's
  // drift and flicker phases that the world seed gives; any other value redraws them (never
  // the layout, textures or the walkers' routes and speeds).
  uint64_t noise_seed = 0;
};

// Lanes of the layout, where a robot can drive: y of the three long lanes, x of the two
// cross aisles.
struct GarageLanes {
  std::vector<double> lane_y;
  std::vector<double> aisle_x;
};

GarageLanes LanesOf(const GarageOptions& options);

// Builds the scene with its lighting baked. `extra_dynamic` objects (a scenario's
// occluder, for instance) are added as they are; those with texture < 0 get a clothing
// texture of the garage.
render::Scene BuildParkingGarage(const GarageOptions& options,
                                 std::vector<render::DynamicObject> extra_dynamic = {});

// A person-sized mesh (body, head, arms) in its own frame: x forward, z up, feet at z = 0.
render::Mesh PersonMesh(int texture);

}  // namespace mfvins::sim
