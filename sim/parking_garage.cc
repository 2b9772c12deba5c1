#include "sim/parking_garage.h"

#include <cmath>
#include <string>

#include "sim/procedural_textures.h"

namespace mfvins::sim {
namespace {

using render::Mesh;
using render::Scene;
using render::Texture;
using render::Vec3f;

constexpr double kBayDepth = 4.8;  // perpendicular bays on each side of a pillar row
constexpr double kBayWidth = 2.6;
constexpr float kPaintLift = 0.002f;  // markings sit 2 mm above the floor

double RowY(const GarageOptions& o, int row) { return row == 0 ? 0.3 * o.width : 0.7 * o.width; }

struct TextureSet {
  int floor, ceiling, paint, plain_wall, tiles, hazard, dark, wheel, window;
  std::vector<int> posters, signs, car_paint, clothing;
  // Surface detail (GarageOptions::surface_detail); -1 without it.
  int floor_marked = -1, glass = -1, pipe = -1, tray = -1, housing = -1, switch_box = -1;
  std::vector<int> plates, head_lights, tail_lights, rims, bay_numbers;
};

// Decal textures hold their picture in the top kDecalBand of the rows (wide quads).
constexpr double kDecalBand = 0.25;

int AddTexture(Scene& scene, const std::string& name, const cv::Mat& img) {
  scene.textures.push_back(Texture::FromImage(name, img));
  return static_cast<int>(scene.textures.size()) - 1;
}

TextureSet MakeTextures(const GarageOptions& o, Scene& scene) {
  const int n = o.texture_size;
  TextureSet t;
  Rng r0 = StreamFor(o.seed, "tex.floor");
  t.floor = AddTexture(scene, "floor", ConcreteTexture(r0, n, 0.5, 0.12));
  Rng r1 = StreamFor(o.seed, "tex.ceiling");
  t.ceiling = AddTexture(scene, "ceiling", BoardFormCeilingTexture(r1, n));
  Rng r2 = StreamFor(o.seed, "tex.paint");
  t.paint = AddTexture(scene, "paint", PaintTexture(r2, 64, 0.92));
  t.plain_wall = AddTexture(scene, "plain_wall", PlainTexture(64, 0.6));
  Rng r3 = StreamFor(o.seed, "tex.tiles");
  t.tiles = AddTexture(scene, "wall_tiles", WallTileTexture(r3, n, 8));
  Rng r4 = StreamFor(o.seed, "tex.hazard");
  t.hazard = AddTexture(scene, "hazard", HazardStripeTexture(r4, 128));
  t.dark = AddTexture(scene, "dark", PlainTexture(64, 0.08));
  t.wheel = AddTexture(scene, "wheel", PlainTexture(64, 0.06));
  Rng r5 = StreamFor(o.seed, "tex.window");
  t.window = AddTexture(scene, "window", CarWindowTexture(r5, 128));
  for (int i = 0; i < 6; ++i) {
    Rng r = StreamFor(o.seed, "tex.poster", i);
    t.posters.push_back(AddTexture(scene, "poster" + std::to_string(i), PosterTexture(r, n)));
  }
  const char* words[] = {"P", "B2", "EXIT", "A1", "A2", "A3", "B1", "STOP", "10km/h", "C4"};
  for (int i = 0; i < 10; ++i) {
    Rng r = StreamFor(o.seed, "tex.sign", i);
    t.signs.push_back(
        AddTexture(scene, std::string("sign_") + words[i], SignTexture(r, 256, words[i])));
  }
  for (int i = 0; i < 5; ++i) {
    Rng r = StreamFor(o.seed, "tex.car", i);
    const double level = 0.15 + 0.17 * i;
    t.car_paint.push_back(
        AddTexture(scene, "car" + std::to_string(i), CarPaintTexture(r, 128, level)));
  }
  for (int i = 0; i < 3; ++i) {
    Rng r = StreamFor(o.seed, "tex.clothing", i);
    t.clothing.push_back(
        AddTexture(scene, "clothing" + std::to_string(i), ClothingTexture(r, 128)));
  }
  if (!o.surface_detail) return t;
  {
    Rng base = StreamFor(o.seed, "tex.floor");  // the floor's own concrete, then its marks
    Rng marks = StreamFor(o.seed, "detail.tex.tyre_marks");
    t.floor_marked = AddTexture(scene, "floor_marked",
                                WithTyreMarks(marks, ConcreteTexture(base, n, 0.5, 0.12)));
  }
  Rng rg = StreamFor(o.seed, "detail.tex.glass");
  t.glass = AddTexture(scene, "car_glass", CarGlassTexture(rg, 128));
  Rng rp = StreamFor(o.seed, "detail.tex.pipe");
  t.pipe = AddTexture(scene, "pipe", PaintTexture(rp, 64, 0.75));
  Rng rt = StreamFor(o.seed, "detail.tex.tray");
  t.tray = AddTexture(scene, "cable_tray", CableTrayTexture(rt, 128));
  Rng rh = StreamFor(o.seed, "detail.tex.housing");
  t.housing = AddTexture(scene, "lamp_housing", PaintTexture(rh, 64, 0.35));
  Rng rs = StreamFor(o.seed, "detail.tex.switch_box");
  t.switch_box = AddTexture(scene, "switch_box", SignTexture(rs, 128, "230V"));
  for (int i = 0; i < 8; ++i) {
    Rng r = StreamFor(o.seed, "detail.tex.plate", i);
    t.plates.push_back(
        AddTexture(scene, "plate" + std::to_string(i), PlateTexture(r, 256, kDecalBand)));
  }
  for (int i = 0; i < 4; ++i) {
    Rng rh2 = StreamFor(o.seed, "detail.tex.head_light", i);
    t.head_lights.push_back(AddTexture(scene, "head_light" + std::to_string(i),
                                       LightClusterTexture(rh2, 128, kDecalBand, 0.95)));
    Rng rt2 = StreamFor(o.seed, "detail.tex.tail_light", i);
    t.tail_lights.push_back(AddTexture(scene, "tail_light" + std::to_string(i),
                                       LightClusterTexture(rt2, 128, kDecalBand, 0.45)));
    Rng rr = StreamFor(o.seed, "detail.tex.rim", i);
    t.rims.push_back(AddTexture(scene, "rim" + std::to_string(i), WheelRimTexture(rr, 128)));
  }
  for (int i = 0; i < 12; ++i) {
    Rng r = StreamFor(o.seed, "detail.tex.bay_number", i);
    const std::string text =
        std::string(1, static_cast<char>('A' + i % 3)) + std::to_string(10 + i);
    t.bay_numbers.push_back(
        AddTexture(scene, "bay_" + text, BayNumberTexture(r, 256, kDecalBand, text)));
  }
  return t;
}

Mesh NewMesh(const std::string& name, int texture) {
  Mesh m;
  m.name = name;
  m.texture = texture;
  return m;
}

// A car in its own frame: x along its length, centred, wheels on z = 0.
std::vector<Mesh> CarMeshes(const TextureSet& t, int paint, int window, const std::string& name) {
  Mesh body = NewMesh(name + ".body", paint);
  body.AddBox(Vec3f(-2.2f, -0.88f, 0.28f), Vec3f(2.2f, 0.88f, 0.95f), 1.5f, 1e9f, false);
  Mesh cabin = NewMesh(name + ".cabin", window);
  cabin.AddBox(Vec3f(-1.2f, -0.8f, 0.95f), Vec3f(1.0f, 0.8f, 1.42f), 1.6f);
  Mesh wheels = NewMesh(name + ".wheels", t.wheel);
  for (float x : {-1.4f, 1.4f})
    for (float y : {-0.9f, 0.68f})
      wheels.AddBox(Vec3f(x - 0.32f, y, 0.0f), Vec3f(x + 0.32f, y + 0.22f, 0.62f), 1.0f);
  return {body, cabin, wheels};
}

// A wide decal: a quad whose texture holds its picture in the top kDecalBand of the rows, the
// tile the quad's width along u and its height stretched onto the band along v.
Mesh Decal(const std::string& name, int texture, const Vec3f& origin, const Vec3f& edge_u,
           const Vec3f& edge_v) {
  Mesh m = NewMesh(name, texture);
  const float width = edge_u.norm();
  m.AddQuad(origin, edge_u, edge_v, width);
  const float v_scale = static_cast<float>(kDecalBand) * width / edge_v.norm();
  for (auto& uv : m.uvs) uv.y() *= v_scale;
  return m;
}

// The parked cars' surface detail in the car's frame (CarMeshes'; +x is the front): decals
// 5 mm off the body, so that their corners are surface points, not outlines.
std::vector<Mesh> CarDetailMeshes(const TextureSet& t, int index, const std::string& name) {
  constexpr float kOff = 0.005f;
  const auto pick = [index](const std::vector<int>& v, int salt) {
    return v[static_cast<size_t>(index * 7 + salt) % v.size()];
  };
  std::vector<Mesh> out;
  const auto decal = [&](const std::string& part, int texture, const Vec3f& origin,
                         const Vec3f& edge_u, const Vec3f& edge_v) {
    out.push_back(Decal(name + "." + part, texture, origin, edge_u, edge_v));
  };
  const Vec3f ux(1, 0, 0), uy(0, 1, 0), uz(0, 0, 1);
  // Front (+x): two head lights and the plate; back (-x): two tail lights and the plate.
  for (float y0 : {-0.8f, 0.45f}) {
    decal("head_light", pick(t.head_lights, 0), Vec3f(2.2f + kOff, y0, 0.72f), 0.35f * uy,
          0.1f * uz);
    decal("tail_light", pick(t.tail_lights, 1), Vec3f(-2.2f - kOff, y0 + 0.35f, 0.72f), -0.35f * uy,
          0.1f * uz);
  }
  decal("plate", pick(t.plates, 2), Vec3f(2.2f + kOff, -0.26f, 0.42f), 0.52f * uy, 0.12f * uz);
  decal("plate", pick(t.plates, 3), Vec3f(-2.2f - kOff, 0.26f, 0.42f), -0.52f * uy, 0.12f * uz);
  // Door handles on both sides.
  for (float x0 : {-0.55f, 0.35f}) {
    decal("handle", t.dark, Vec3f(x0 + 0.16f, 0.88f + kOff, 0.8f), -0.16f * ux, 0.035f * uz);
    decal("handle", t.dark, Vec3f(x0, -0.88f - kOff, 0.8f), 0.16f * ux, 0.035f * uz);
  }
  // Rims on the wheels' outer faces (square decals: tile = their size).
  for (float x : {-1.4f, 1.4f}) {
    Mesh rim = NewMesh(name + ".rim", pick(t.rims, static_cast<int>(x > 0)));
    rim.AddQuad(Vec3f(x - 0.29f, 0.9f + kOff, 0.03f), 0.58f * uz, 0.58f * ux, 0.58f);
    rim.AddQuad(Vec3f(x - 0.29f, -0.9f - kOff, 0.03f), 0.58f * ux, 0.58f * uz, 0.58f);
    out.push_back(std::move(rim));
  }
  return out;
}

void Transform(Mesh& m, double yaw, const Vec3f& offset) {
  const Eigen::Matrix3f R =
      Eigen::AngleAxisf(static_cast<float>(yaw), Vec3f::UnitZ()).toRotationMatrix();
  for (auto& v : m.vertices) v = R * v + offset;
  for (auto& n : m.normals) n = R * n;
}

}  // namespace

GarageLanes LanesOf(const GarageOptions& o) {
  GarageLanes lanes;
  const double row0 = RowY(o, 0), row1 = RowY(o, 1);
  lanes.lane_y = {0.5 * (row0 - kBayDepth), 0.5 * (row0 + row1),
                  0.5 * (row1 + kBayDepth + o.width)};
  lanes.aisle_x = {3.5, o.length - 3.5};
  return lanes;
}

Mesh PersonMesh(int texture) {
  Mesh m = NewMesh("person", texture);
  m.AddBox(Vec3f(-0.12f, -0.18f, 0.0f), Vec3f(0.12f, -0.02f, 0.85f), 0.5f);  // legs
  m.AddBox(Vec3f(-0.12f, 0.02f, 0.0f), Vec3f(0.12f, 0.18f, 0.85f), 0.5f);
  m.AddBox(Vec3f(-0.14f, -0.24f, 0.85f), Vec3f(0.14f, 0.24f, 1.5f), 0.5f);  // torso
  m.AddBox(Vec3f(-0.1f, -0.34f, 0.9f), Vec3f(0.1f, -0.24f, 1.45f), 0.5f);   // arms
  m.AddBox(Vec3f(-0.1f, 0.24f, 0.9f), Vec3f(0.1f, 0.34f, 1.45f), 0.5f);
  m.AddBox(Vec3f(-0.11f, -0.1f, 1.52f), Vec3f(0.11f, 0.1f, 1.75f), 0.3f);  // head
  return m;
}

render::Scene BuildParkingGarage(const GarageOptions& o,
                                 std::vector<render::DynamicObject> extra_dynamic) {
  Scene scene;
  const TextureSet t = MakeTextures(o, scene);
  const float L = static_cast<float>(o.length), W = static_cast<float>(o.width);
  const float H = static_cast<float>(o.height);
  const float cell = 1.0f;  // lighting resolution of large surfaces

  // Floor and ceiling.
  Mesh floor = NewMesh("floor", o.surface_detail ? t.floor_marked : t.floor);
  floor.AddQuad(Vec3f(0, 0, 0), Vec3f(L, 0, 0), Vec3f(0, W, 0), 3.0f, cell);
  scene.static_meshes.push_back(floor);
  Mesh ceiling = NewMesh("ceiling", t.ceiling);
  ceiling.AddQuad(Vec3f(0, 0, H), Vec3f(0, W, 0), Vec3f(L, 0, 0), 4.0f, cell);
  scene.static_meshes.push_back(ceiling);

  // Outer walls in 4 m segments: tiles, posters, concrete or plain. The wall at y = width
  // is mostly plain (the paper's textureless side); an opening with a ramp cuts y = 0.
  Rng wall_rng = StreamFor(o.seed, "layout.walls");
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const float opening_x0 = std::round(0.45f * L / 4.0f) * 4.0f, opening_x1 = opening_x0 + 8.0f;
  struct WallSide {
    Vec3f start, dir;
    float len;
    bool plain_side;
    bool has_opening;
  };
  const WallSide sides[] = {{Vec3f(0, 0, 0), Vec3f(1, 0, 0), L, false, true},
                            {Vec3f(L, W, 0), Vec3f(-1, 0, 0), L, true, false},
                            {Vec3f(0, W, 0), Vec3f(0, -1, 0), W, false, false},
                            {Vec3f(L, 0, 0), Vec3f(0, 1, 0), W, false, false}};
  int poster_count = 0;
  for (int s = 0; s < 4; ++s) {
    const WallSide& side = sides[s];
    const int segments = static_cast<int>(std::round(side.len / 4.0f));
    const float seg_len = side.len / segments;
    for (int k = 0; k < segments; ++k) {
      const Vec3f a = side.start + side.dir * (k * seg_len);
      const float along = s == 0 ? a.x() : 0.0f;
      if (side.has_opening && along >= opening_x0 - 1e-3f && along < opening_x1 - 1e-3f) continue;
      const double pick = uni(wall_rng);
      const bool plain = side.plain_side ? (k > 1 && k < segments - 2) || pick < 0.5
                                         : pick < o.plain_wall_fraction;
      // Walls face inward: edges up then along the wall (normal = up x dir points inside).
      const int tex = plain ? t.plain_wall : (pick < 0.7 ? t.tiles : t.floor);
      Mesh wall = NewMesh("wall", tex);
      wall.AddQuad(a, Vec3f(0, 0, H), side.dir * seg_len, tex == t.tiles ? 2.4f : 3.0f, cell);
      scene.static_meshes.push_back(wall);
      if (!plain && uni(wall_rng) < 0.45) {
        // A poster 1.2 m wide, 0.9 m above the floor, 1 cm off the wall.
        const Vec3f inward = Vec3f(0, 0, 1).cross(side.dir);
        Mesh poster = NewMesh("poster", t.posters[poster_count++ % t.posters.size()]);
        poster.AddQuad(a + side.dir * (0.5f * seg_len + 0.6f) + Vec3f(0, 0, 0.9f) + 0.01f * inward,
                       -1.2f * side.dir, Vec3f(0, 0, 1.2f), 1.2f);
        scene.static_meshes.push_back(poster);
      }
    }
  }
  // The opening: a dark ramp climbing out of the garage through the wall at y = 0.
  {
    Mesh ramp = NewMesh("ramp", t.floor);
    ramp.AddQuad(Vec3f(opening_x0, 0, 0), Vec3f(0, -10.0f, 2.0f), Vec3f(8.0f, 0, 0), 3.0f, cell);
    scene.static_meshes.push_back(ramp);
    Mesh sides_mesh = NewMesh("ramp_walls", t.dark);
    // Side walls face into the ramp; an end wall closes it 10 m out.
    sides_mesh.AddQuad(Vec3f(opening_x0, 0, 0), Vec3f(0, 0, H + 2.0f), Vec3f(0, -10.0f, 0), 3.0f,
                       cell);
    sides_mesh.AddQuad(Vec3f(opening_x1, -10.0f, 0), Vec3f(0, 0, H + 2.0f), Vec3f(0, 10.0f, 0),
                       3.0f, cell);
    sides_mesh.AddQuad(Vec3f(opening_x0, -10.0f, 0), Vec3f(0, 0, H + 2.0f), Vec3f(8.0f, 0, 0), 3.0f,
                       cell);
    sides_mesh.AddQuad(Vec3f(opening_x0, -10.0f, H + 2.0f), Vec3f(0, 10.0f, 0), Vec3f(8.0f, 0, 0),
                       3.0f, cell);
    scene.static_meshes.push_back(sides_mesh);
  }

  // Pillar rows with perpendicular bays on both sides.
  Rng bay_rng = StreamFor(o.seed, "layout.bays");
  int car_index = 0, sign_index = 0, bay_number = 0, pillar_index = 0;
  for (int row = 0; row < 2; ++row) {
    const float y_row = static_cast<float>(RowY(o, row));
    for (float x = static_cast<float>(o.pillar_spacing); x < L - 6.0f;
         x += static_cast<float>(o.pillar_spacing)) {
      Mesh pillar = NewMesh("pillar", t.floor);
      pillar.AddBox(Vec3f(x - 0.3f, y_row - 0.3f, 1.0f), Vec3f(x + 0.3f, y_row + 0.3f, H), 1.5f,
                    1.0f, false);
      scene.static_meshes.push_back(pillar);
      Mesh band = NewMesh("pillar_band", t.hazard);
      band.AddBox(Vec3f(x - 0.3f, y_row - 0.3f, 0.0f), Vec3f(x + 0.3f, y_row + 0.3f, 1.0f), 0.6f,
                  1.0f, false);
      scene.static_meshes.push_back(band);
      // Signs on both lane-facing sides of the pillar.
      for (float side : {-1.0f, 1.0f}) {
        Mesh sign = NewMesh("pillar_sign", t.signs[sign_index++ % t.signs.size()]);
        const float yf = y_row + side * 0.31f;
        sign.AddQuad(Vec3f(x + side * 0.25f, yf, 1.4f), Vec3f(-side * 0.5f, 0, 0),
                     Vec3f(0, 0, 0.5f), 0.5f);
        scene.static_meshes.push_back(sign);
      }
      if (o.surface_detail && pillar_index % 2 == 0) {
        // A switch box's front, flush on the pillar's +x face (0.25 x 0.25 m).
        Mesh box = NewMesh("switch_box", t.switch_box);
        box.AddQuad(Vec3f(x + 0.305f, y_row - 0.125f, 1.95f), Vec3f(0, 0.25f, 0),
                    Vec3f(0, 0, 0.25f), 0.25f);
        scene.static_meshes.push_back(box);
      }
      ++pillar_index;
    }
    // Bays between pillar positions, both sides of the row.
    for (float side : {-1.0f, 1.0f}) {
      for (float x0 = static_cast<float>(o.pillar_spacing) * 0.5f + 0.0f; x0 + kBayWidth < L - 6.0f;
           x0 += kBayWidth) {
        // Bay line (12 cm wide, along y) at the bay's start.
        Mesh line = NewMesh("bay_line", t.paint);
        const float y_in = y_row + side * 0.3f,
                    y_out = y_row + side * static_cast<float>(kBayDepth);
        line.AddQuad(Vec3f(x0, std::min(y_in, y_out), kPaintLift), Vec3f(0.12f, 0, 0),
                     Vec3f(0, std::abs(y_out - y_in), 0), 1.0f);
        scene.static_meshes.push_back(line);
        if (o.surface_detail) {
          // The bay's number, painted in the lane just outside it (1.2 x 0.3 m).
          const float y_near = y_out + side * 0.1f, y_far = y_out + side * 0.4f;
          scene.static_meshes.push_back(Decal("bay_number",
                                              t.bay_numbers[bay_number++ % t.bay_numbers.size()],
                                              Vec3f(x0 + 0.7f, std::min(y_near, y_far), kPaintLift),
                                              Vec3f(1.2f, 0, 0), Vec3f(0, 0.3f, 0)));
        }
        if (uni(bay_rng) >= o.bay_occupancy) continue;
        const float cx = x0 + 0.5f * static_cast<float>(kBayWidth);
        if (std::fmod(std::abs(cx), static_cast<float>(o.pillar_spacing)) < 1.2f)
          continue;  // pillar there
        const float cy = y_row + side * 2.6f;
        const double yaw = side * M_PI / 2 + (uni(bay_rng) - 0.5) * 0.08;
        const int paint = t.car_paint[car_index % t.car_paint.size()];
        const std::string car_name = "car" + std::to_string(car_index);
        Vec3f body_offset = Vec3f::Zero();
        bool first = true;
        for (Mesh m : CarMeshes(t, paint, o.surface_detail ? t.glass : t.window, car_name)) {
          const Vec3f offset(cx + (uni(bay_rng) - 0.5f) * 0.2f, cy, 0);
          if (first) body_offset = offset;
          first = false;
          Transform(m, yaw, offset);
          scene.static_meshes.push_back(std::move(m));
        }
        if (o.surface_detail) {
          for (Mesh m : CarDetailMeshes(t, car_index, car_name)) {
            Transform(m, yaw, body_offset);
            scene.static_meshes.push_back(std::move(m));
          }
        }
        ++car_index;
      }
    }
  }

  // Lane markings: dashed centre lines along the long lanes, solid along the aisles.
  const GarageLanes lanes = LanesOf(o);
  for (double y : lanes.lane_y) {
    for (float x = 5.0f; x < L - 5.0f; x += 4.0f) {
      Mesh dash = NewMesh("lane_dash", t.paint);
      dash.AddQuad(Vec3f(x, static_cast<float>(y) - 0.075f, kPaintLift), Vec3f(2.0f, 0, 0),
                   Vec3f(0, 0.15f, 0), 1.0f);
      scene.static_meshes.push_back(dash);
    }
  }
  for (double x : lanes.aisle_x) {
    Mesh line = NewMesh("aisle_line", t.paint);
    line.AddQuad(Vec3f(static_cast<float>(x) - 0.075f, 2.0f, kPaintLift), Vec3f(0.15f, 0, 0),
                 Vec3f(0, W - 4.0f, 0), 1.0f, cell);
    scene.static_meshes.push_back(line);
  }

  // Lamps and their fixtures above the lanes and aisles.
  auto add_lamp = [&](float x, float y, bool along_x) {
    render::Lamp lamp;
    lamp.position = Vec3f(x, y, H - 0.08f);
    lamp.intensity = o.lamp_intensity;
    lamp.radius = 3.0f;
    scene.lamps.push_back(lamp);
    Mesh fixture = NewMesh("lamp", t.paint);
    fixture.emissive = 2.5f;
    const Vec3f half = along_x ? Vec3f(0.6f, 0.1f, 0.03f) : Vec3f(0.1f, 0.6f, 0.03f);
    fixture.AddBox(lamp.position - half, lamp.position + half, 1.0f);
    scene.static_meshes.push_back(fixture);
    if (o.surface_detail) {
      // The fixture's housing, between it and the ceiling.
      Mesh housing = NewMesh("lamp_housing", t.housing);
      const Vec3f hh = along_x ? Vec3f(0.7f, 0.16f, 0.025f) : Vec3f(0.16f, 0.7f, 0.025f);
      const Vec3f c(x, y, H - 0.025f);
      housing.AddBox(c - hh, c + hh, 1.0f);
      scene.static_meshes.push_back(housing);
    }
  };
  for (double y : lanes.lane_y)
    for (float x = 4.0f; x < L - 2.0f; x += static_cast<float>(o.lamp_spacing))
      add_lamp(x, static_cast<float>(y), true);
  for (double x : lanes.aisle_x)
    for (float y = 7.0f; y < W - 4.0f; y += static_cast<float>(o.lamp_spacing))
      add_lamp(static_cast<float>(x), y, false);

  if (o.surface_detail) {
    // Under the ceiling: a pipe beside each long lane with a sprinkler every 3 m, and a cable
    // tray beside the central lane (its underside, seen from below).
    for (double y : lanes.lane_y) {
      const float yp = static_cast<float>(y) + 1.6f;
      Mesh pipe = NewMesh("pipe", t.pipe);
      pipe.AddBox(Vec3f(2.0f, yp - 0.06f, H - 0.3f), Vec3f(L - 2.0f, yp + 0.06f, H - 0.18f), 1.0f);
      scene.static_meshes.push_back(pipe);
      Mesh sprinklers = NewMesh("sprinklers", t.pipe);
      for (float x = 3.5f; x < L - 2.5f; x += 3.0f)
        sprinklers.AddBox(Vec3f(x - 0.025f, yp - 0.025f, H - 0.38f),
                          Vec3f(x + 0.025f, yp + 0.025f, H - 0.3f), 0.2f);
      scene.static_meshes.push_back(sprinklers);
    }
    const float yt = static_cast<float>(lanes.lane_y[1]) - 2.0f;
    Mesh tray = NewMesh("cable_tray", t.tray);
    tray.AddQuad(Vec3f(2.0f, yt - 0.3f, H - 0.4f), Vec3f(0, 0.3f, 0), Vec3f(L - 4.0f, 0, 0), 0.3f);
    scene.static_meshes.push_back(tray);
  }

  // Hanging signs over the central lane.
  for (int k = 0; k < 3; ++k) {
    Mesh sign = NewMesh("hanging_sign", t.signs[(k * 3) % t.signs.size()]);
    const float x = L * (0.25f + 0.25f * k);
    sign.AddBox(Vec3f(x - 0.02f, static_cast<float>(lanes.lane_y[1]) - 0.6f, H - 0.75f),
                Vec3f(x + 0.02f, static_cast<float>(lanes.lane_y[1]) + 0.6f, H - 0.35f), 1.2f);
    scene.static_meshes.push_back(sign);
  }

  // Moving pedestrians (walking up and down the cross aisles) and a vehicle (central lane).
  for (int p = 0; p < o.pedestrians; ++p) {
    Rng r = StreamFor(o.seed, "dynamic.person", p);
    const double x = lanes.aisle_x[p % 2] + (uni(r) - 0.5) * 2.0;
    const double y0 = 6.0 + uni(r) * 4.0, y1 = o.width - 6.0 - uni(r) * 4.0;
    const double speed = 1.0 + 0.4 * uni(r);
    double phase = uni(r) * 100.0;
    if (o.noise_seed != 0) {
      Rng rp = StreamFor(o.noise_seed, "noise.person.phase", p);
      phase = uni(rp) * 100.0;
    }
    render::DynamicObject person{PersonMesh(t.clothing[p % t.clothing.size()]), nullptr};
    person.T_w_o = [=](double time) {
      // Back and forth between y0 and y1.
      const double span = y1 - y0, s = std::fmod((time + phase) * speed, 2 * span);
      const bool back = s > span;
      const double y = back ? y1 - (s - span) : y0 + s;
      return SE3(ExpQuat(Vec3(0, 0, back ? -M_PI / 2 : M_PI / 2)), Vec3(x, y, 0.0));
    };
    scene.dynamic_objects.push_back(std::move(person));
  }
  if (o.moving_vehicle) {
    std::vector<Mesh> car = CarMeshes(t, t.car_paint[1], t.window, "moving_car");
    Mesh merged = car[0];
    for (size_t i = 1; i < car.size(); ++i) {
      // Merge the car's parts into one mesh (one texture: the body's) for the dynamic path.
      const int base = static_cast<int>(merged.vertices.size());
      merged.vertices.insert(merged.vertices.end(), car[i].vertices.begin(), car[i].vertices.end());
      merged.normals.insert(merged.normals.end(), car[i].normals.begin(), car[i].normals.end());
      merged.uvs.insert(merged.uvs.end(), car[i].uvs.begin(), car[i].uvs.end());
      for (const auto& tri : car[i].triangles)
        merged.triangles.push_back(tri + Eigen::Vector3i::Constant(base));
    }
    const double y = lanes.lane_y[1] - 1.2, x0 = 10.0, x1 = o.length - 10.0;
    render::DynamicObject vehicle{merged, nullptr};
    vehicle.T_w_o = [=](double time) {
      const double span = x1 - x0, s = std::fmod(time * 2.0, 2 * span);
      const bool back = s > span;
      return SE3(ExpQuat(Vec3(0, 0, back ? M_PI : 0.0)),
                 Vec3(back ? x1 - (s - span) : x0 + s, y, 0.0));
    };
    scene.dynamic_objects.push_back(std::move(vehicle));
  }
  for (auto& d : extra_dynamic) {
    if (d.mesh.texture < 0) d.mesh.texture = t.clothing[1 % t.clothing.size()];
    scene.dynamic_objects.push_back(std::move(d));
  }

  // Light drifts slowly (+-4 %, 30 s period) and flickers slightly (1 %, 7.3 Hz).
  double drift_phase = 0.0, flicker_phase = 0.0;
  if (o.noise_seed != 0) {
    Rng rl = StreamFor(o.noise_seed, "noise.light.phase");
    drift_phase = 2 * M_PI * uni(rl);
    flicker_phase = 2 * M_PI * uni(rl);
  }
  scene.light_scale = [drift_phase, flicker_phase](double time) {
    return static_cast<float>(1.0 + 0.04 * std::sin(2 * M_PI * time / 30.0 + drift_phase) +
                              0.01 * std::sin(2 * M_PI * 7.3 * time + flicker_phase));
  };
  scene.ambient = 0.1f;
  scene.BakeLighting();
  return scene;
}

}  // namespace mfvins::sim
