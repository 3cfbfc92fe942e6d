#include "server/slice_protocol.h"

#include <bit>
#include <nlohmann/json.hpp>

namespace ibrac::server {

namespace {

using json = nlohmann::json;

json triple(const int v[3]) {
  return json::array({v[0], v[1], v[2]});
}

// The physical transform as 3 rows of 4 (section 3.5).
json physical_json(const IndexToPhysical& t) {
  json rows = json::array();
  for (const auto& row : t.m) rows.push_back(json::array({row[0], row[1], row[2], row[3]}));
  return rows;
}

}  // namespace

std::string volume_info_json(const VolumeRenderer& volume) {
  const VolumeData& d = volume.data();
  const VolumeOrientation world = volume.world_orientation();
  json slices = json::object();
  for (const SliceOrientation o :
       {SliceOrientation::kSagittal, SliceOrientation::kCoronal, SliceOrientation::kAxial})
    slices[slice_orientation_name(o)] = slice_count(world, d.grid, o);
  return json{{"dims", triple(d.grid.dims)},
              {"sample_type", d.sample_type},
              {"value_range", {d.file_values.value(0.0), d.file_values.value(1.0)}},
              {"space", d.physical.space},
              {"slices", slices}}
      .dump(-1, ' ', false, json::error_handler_t::replace);
}

StatusOr<SliceReply> make_slice_reply(const VolumeRenderer& volume, std::optional<int64_t> id,
                                      int scene_index, SliceOrientation orientation, int position) {
  SliceReply r;
  r.id = id;
  r.scene_index = scene_index;
  IBRAC_ASSIGN_OR_RETURN(r.geometry, slice_geometry(volume.world_orientation(), volume.data().grid,
                                                    orientation, position));
  r.values = slice_values(volume.data(), r.geometry);
  return r;
}

std::string slice_message(const SliceReply& r, const VolumeRenderer& volume) {
  const SliceGeometry& g = r.geometry;
  const VolumeData& d = volume.data();
  json j{{"type", "slice"},
         {"id", r.id ? json(*r.id) : json(nullptr)},
         {"scene_index", r.scene_index},
         {"orientation", slice_orientation_name(g.orientation)},
         {"position", g.position},
         {"count", g.count},
         {"width", g.width},
         {"height", g.height},
         {"origin", triple(g.origin)},
         {"right", triple(g.right)},
         {"down", triple(g.down)},
         {"normal_axis", g.normal_axis},
         {"normal_step", g.normal_step},
         {"pixel_spacing", {g.pixel_spacing[0], g.pixel_spacing[1]}},
         {"index_to_physical", physical_json(d.physical)},
         {"space", d.physical.space},
         {"value_range", {d.file_values.value(0.0), d.file_values.value(1.0)}},
         {"bytes", 4 * r.values.size()}};
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::vector<uint8_t> slice_payload(const SliceReply& r) {
  std::vector<uint8_t> out(4 * r.values.size());
  for (size_t i = 0; i < r.values.size(); ++i) {
    const uint32_t bits = std::bit_cast<uint32_t>(r.values[i]);
    for (int b = 0; b < 4; ++b) out[4 * i + b] = static_cast<uint8_t>(bits >> (8 * b));
  }
  return out;
}

}  // namespace ibrac::server
