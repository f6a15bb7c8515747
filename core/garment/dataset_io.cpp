#include "core/garment/dataset_io.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/util/error.h"
#include "core/util/files.h"

namespace pd {
namespace {

using json = nlohmann::json;
constexpr char kMagic[8] = {'P', 'D', 'G', 'A', 'R', 'M', '0', '1'};
constexpr int kParamFloats = 85;  // pose 72, betas 10, trans 3
constexpr size_t kHeaderBytes = 32;

void put_u32(std::string& s, uint32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); }
void put_floats(std::string& s, const float* p, size_t n) { s.append(reinterpret_cast<const char*>(p), n * 4); }

json parse_json_file(const std::string& path) {
  std::string text = read_file(path);
  try {
    return json::parse(text);
  } catch (const std::exception& e) {
    throw_error(path, std::string("invalid JSON: ") + e.what());
  }
}

template <class T>
T get_field(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw_error(where, std::string("missing field '") + key + "'");
  try {
    return j.at(key).get<T>();
  } catch (const std::exception& e) {
    throw_error(where, std::string("field '") + key + "' has the wrong type: " + e.what());
  }
}

}  // namespace

void write_outfit(const std::string& dataset_dir, const OutfitData& o) {
  const std::string dir = dataset_dir + "/" + o.id;
  const int nv = o.rest.num_vertices();
  const size_t S = o.samples.size();
  for (size_t s = 0; s < S; ++s) {
    if (o.samples[s].vertices.size() != static_cast<size_t>(nv) * 3)
      throw_error("write_outfit " + o.id, "sample " + std::to_string(s) + " has " +
                                              std::to_string(o.samples[s].vertices.size() / 3) +
                                              " vertices, rest mesh has " + std::to_string(nv));
    if (o.samples[s].points.size() != static_cast<size_t>(kDatasetPoints) * 3)
      throw_error("write_outfit " + o.id, "sample " + std::to_string(s) + " must have 8192 points");
  }
  std::string bin;
  bin.reserve(kHeaderBytes + S * 4 * (kParamFloats + 3 * (kDatasetPoints + nv)));
  bin.append(kMagic, 8);
  put_u32(bin, kDatasetVersion);
  put_u32(bin, static_cast<uint32_t>(S));
  put_u32(bin, static_cast<uint32_t>(nv));
  put_u32(bin, kDatasetPoints);
  put_u32(bin, kParamFloats);
  put_u32(bin, 0);
  for (const auto& s : o.samples) {
    put_floats(bin, s.pose.data(), 72);
    put_floats(bin, s.betas.data(), 10);
    put_floats(bin, s.trans.data(), 3);
  }
  for (const auto& s : o.samples) put_floats(bin, s.points.data(), s.points.size());
  for (const auto& s : o.samples) put_floats(bin, s.vertices.data(), s.vertices.size());

  json meta;
  meta["id"] = o.id;
  meta["class"] = o.garment_class;
  meta["body"] = o.body_path;
  try {
    meta["params"] = json::parse(o.params_json);
  } catch (const std::exception& e) {
    throw_error("write_outfit " + o.id, std::string("params_json is not JSON: ") + e.what());
  }
  meta["num_vertices"] = nv;
  meta["num_faces"] = o.rest.num_faces();
  meta["num_samples"] = S;
  meta["num_points"] = kDatasetPoints;
  json pieces = json::array();
  for (const auto& p : o.pieces)
    pieces.push_back({{"name", p.name}, {"first_vertex", p.first_vertex}, {"num_vertices", p.num_vertices}});
  meta["pieces"] = pieces;
  meta["hem_vertices"] = o.hem_vertices;
  json samples = json::array();
  for (const auto& s : o.samples) samples.push_back({{"sequence", s.sequence}, {"standing", s.standing}});
  meta["samples"] = samples;

  std::filesystem::create_directories(dir);
  write_file_atomic(dir + "/samples.bin", bin);
  write_obj(dir + "/rest.obj", o.rest, "PointDrape rest mesh, outfit " + o.id + " (" + o.garment_class + ")");
  write_file_atomic(dir + "/outfit.json", meta.dump(1) + "\n");
}

void write_dataset_info(const std::string& dataset_dir, const DatasetInfo& info) {
  json j;
  j["format"] = "pointdrape-garment-dataset";
  j["version"] = kDatasetVersion;
  j["split"] = info.split;
  j["seed"] = info.seed;
  j["effective_seed"] = info.effective_seed;
  j["generator"] = info.generator;
  j["num_points"] = kDatasetPoints;
  try {
    j["config"] = json::parse(info.config_json);
  } catch (...) {
    j["config"] = json::object();
  }
  j["outfits"] = info.outfit_ids;
  write_file_atomic(dataset_dir + "/dataset.json", j.dump(1) + "\n");
}

DatasetInfo read_dataset_info(const std::string& dataset_dir) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dataset_dir)) throw_error(dataset_dir, "not a dataset folder (does not exist)");
  DatasetInfo info;
  const std::string path = dataset_dir + "/dataset.json";
  if (fs::exists(path)) {
    json j = parse_json_file(path);
    if (get_field<std::string>(j, "format", path) != "pointdrape-garment-dataset")
      throw_error(path, "field 'format': expected \"pointdrape-garment-dataset\"");
    int version = get_field<int>(j, "version", path);
    if (version != kDatasetVersion)
      throw_error(path, "field 'version': expected " + std::to_string(kDatasetVersion) + ", got " +
                            std::to_string(version));
    info.split = j.value("split", "");
    info.seed = j.value("seed", uint64_t{0});
    info.effective_seed = j.value("effective_seed", uint64_t{0});
    info.generator = j.value("generator", "");
    if (j.contains("config")) info.config_json = j["config"].dump();
    info.outfit_ids = get_field<std::vector<std::string>>(j, "outfits", path);
  } else {
    // An interrupted generation: every complete outfit folder counts.
    for (const auto& e : fs::directory_iterator(dataset_dir))
      if (e.is_directory() && fs::exists(e.path() / "outfit.json") && fs::exists(e.path() / "samples.bin"))
        info.outfit_ids.push_back(e.path().filename().string());
    std::sort(info.outfit_ids.begin(), info.outfit_ids.end());
    if (info.outfit_ids.empty()) throw_error(dataset_dir, "no dataset.json and no outfit folders found");
  }
  return info;
}

OutfitData read_outfit(const std::string& dataset_dir, const std::string& id, bool with_points, bool with_vertices) {
  const std::string dir = dataset_dir + "/" + id;
  const std::string meta_path = dir + "/outfit.json";
  json meta = parse_json_file(meta_path);
  OutfitData o;
  o.id = get_field<std::string>(meta, "id", meta_path);
  o.garment_class = get_field<std::string>(meta, "class", meta_path);
  o.body_path = meta.value("body", "default");
  o.params_json = meta.contains("params") ? meta["params"].dump() : "{}";
  const int nv = get_field<int>(meta, "num_vertices", meta_path);
  const int S = get_field<int>(meta, "num_samples", meta_path);
  if (nv < 0) throw_error(meta_path, "field 'num_vertices': expected >= 0, got " + std::to_string(nv));
  if (S < 0) throw_error(meta_path, "field 'num_samples': expected >= 0, got " + std::to_string(S));
  if (meta.contains("pieces")) {
    if (!meta["pieces"].is_array()) throw_error(meta_path, "field 'pieces': expected an array");
    for (const auto& p : meta["pieces"]) {
      if (!p.is_object()) throw_error(meta_path, "field 'pieces': expected objects {name, first_vertex, num_vertices}");
      GarmentPiece piece{get_field<std::string>(p, "name", meta_path + ": pieces"),
                         get_field<int>(p, "first_vertex", meta_path + ": pieces"),
                         get_field<int>(p, "num_vertices", meta_path + ": pieces")};
      if (piece.first_vertex < 0 || piece.num_vertices < 0 || piece.first_vertex > nv - piece.num_vertices)
        throw_error(meta_path + ": pieces", "piece '" + piece.name + "' (vertices " + std::to_string(piece.first_vertex) +
                                                " + " + std::to_string(piece.num_vertices) + ") lies outside the " +
                                                std::to_string(nv) + " vertices");
      o.pieces.push_back(piece);
    }
  }
  if (meta.contains("hem_vertices")) o.hem_vertices = get_field<std::vector<int32_t>>(meta, "hem_vertices", meta_path);
  o.rest = read_obj(dir + "/rest.obj");
  if (o.rest.num_vertices() != nv)
    throw_error(dir + "/rest.obj", "has " + std::to_string(o.rest.num_vertices()) + " vertices, outfit.json says " +
                                       std::to_string(nv));
  for (int32_t h : o.hem_vertices)
    if (h < 0 || h >= nv) throw_error(meta_path, "field 'hem_vertices': index out of range");

  const std::string bin_path = dir + "/samples.bin";
  std::ifstream in(bin_path, std::ios::binary);
  if (!in) throw_error(bin_path, "cannot open");
  char header[kHeaderBytes];
  if (!in.read(header, kHeaderBytes)) throw_error(bin_path, "truncated header (expected 32 bytes)");
  if (std::memcmp(header, kMagic, 8) != 0) throw_error(bin_path, "bad magic (expected PDGARM01)");
  uint32_t h[6];
  std::memcpy(h, header + 8, sizeof h);
  if (h[0] != kDatasetVersion) throw_error(bin_path, "unsupported version " + std::to_string(h[0]));
  if (h[1] != static_cast<uint32_t>(S) || h[2] != static_cast<uint32_t>(nv) || h[3] != kDatasetPoints ||
      h[4] != kParamFloats)
    throw_error(bin_path, "header (samples " + std::to_string(h[1]) + ", vertices " + std::to_string(h[2]) +
                              ", points " + std::to_string(h[3]) + ") does not match outfit.json (samples " +
                              std::to_string(S) + ", vertices " + std::to_string(nv) + ", points 8192)");
  const uint64_t expect = kHeaderBytes + 4ull * S * (kParamFloats + 3ull * kDatasetPoints + 3ull * nv);
  in.seekg(0, std::ios::end);
  const uint64_t size = static_cast<uint64_t>(in.tellg());
  if (size != expect)
    throw_error(bin_path, "size " + std::to_string(size) + " bytes, expected " + std::to_string(expect) +
                              (size < expect ? " (truncated)" : " (trailing data)"));
  in.seekg(kHeaderBytes);
  std::vector<float> params(static_cast<size_t>(S) * kParamFloats);
  in.read(reinterpret_cast<char*>(params.data()), params.size() * 4);
  o.samples.resize(S);
  const json* smeta = meta.contains("samples") && meta["samples"].is_array() ? &meta["samples"] : nullptr;
  for (int s = 0; s < S; ++s) {
    auto& d = o.samples[s];
    const float* p = params.data() + static_cast<size_t>(s) * kParamFloats;
    std::copy(p, p + 72, d.pose.begin());
    std::copy(p + 72, p + 82, d.betas.begin());
    std::copy(p + 82, p + 85, d.trans.begin());
    if (smeta && s < static_cast<int>(smeta->size())) {
      d.sequence = (*smeta)[s].value("sequence", "");
      d.standing = (*smeta)[s].value("standing", false);
    }
  }
  if (with_points) {
    for (int s = 0; s < S; ++s) {
      o.samples[s].points.resize(3ull * kDatasetPoints);
      in.read(reinterpret_cast<char*>(o.samples[s].points.data()), 12ull * kDatasetPoints);
    }
  }
  if (with_vertices) {
    in.seekg(kHeaderBytes + 4ull * S * (kParamFloats + 3ull * kDatasetPoints));
    for (int s = 0; s < S; ++s) {
      o.samples[s].vertices.resize(3ull * nv);
      in.read(reinterpret_cast<char*>(o.samples[s].vertices.data()), 12ull * nv);
    }
  }
  if (!in) throw_error(bin_path, "read error");
  return o;
}

GarmentFrame load_garment_frame(const std::string& dataset_dir, int outfit_index, int pose_index) {
  DatasetInfo info = read_dataset_info(dataset_dir);
  if (outfit_index < 0 || outfit_index >= static_cast<int>(info.outfit_ids.size()))
    throw_error(dataset_dir, "outfit index " + std::to_string(outfit_index) + " out of range 0.." +
                                 std::to_string(static_cast<int>(info.outfit_ids.size()) - 1));
  OutfitData o = read_outfit(dataset_dir, info.outfit_ids[outfit_index], true, true);
  GarmentFrame f;
  f.outfit_id = o.id;
  f.garment_class = o.garment_class;
  f.params_json = o.params_json;
  f.num_samples = static_cast<int>(o.samples.size());
  f.rest_vertices = o.rest.vertices;
  f.faces = o.rest.faces;
  if (pose_index < 0 || pose_index >= f.num_samples)
    throw_error(dataset_dir + "/" + o.id, "pose index " + std::to_string(pose_index) + " out of range 0.." +
                                              std::to_string(f.num_samples - 1));
  auto& s = o.samples[pose_index];
  f.vertices = std::move(s.vertices);
  f.points = std::move(s.points);
  f.pose = s.pose;
  f.betas = s.betas;
  f.trans = s.trans;
  return f;
}

}  // namespace pd
