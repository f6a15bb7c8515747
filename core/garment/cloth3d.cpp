#include "core/garment/cloth3d.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/garment/dataset_io.h"
#include "core/garment/garment_mesh.h"
#include "core/io/mat5.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/job.h"
#include "core/util/log.h"

namespace pd {
namespace fs = std::filesystem;

namespace {

float half_to_float(uint16_t h) {
  const uint32_t sign = (h & 0x8000u) << 16;
  uint32_t exp = (h >> 10) & 0x1f, mant = h & 0x3ff;
  uint32_t bits;
  if (exp == 0) {
    if (mant == 0) {
      bits = sign;
    } else {  // subnormal
      exp = 127 - 15 + 1;
      while (!(mant & 0x400)) {
        mant <<= 1;
        --exp;
      }
      mant &= 0x3ff;
      bits = sign | (exp << 23) | (mant << 13);
    }
  } else if (exp == 31) {
    bits = sign | 0x7f800000u | (mant << 13);
  } else {
    bits = sign | ((exp - 15 + 127) << 23) | (mant << 13);
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

uint16_t float_to_half(float f) {
  uint32_t x;
  std::memcpy(&x, &f, 4);
  const uint16_t sign = static_cast<uint16_t>((x >> 16) & 0x8000u);
  int exp = static_cast<int>((x >> 23) & 0xff) - 127 + 15;
  uint32_t mant = x & 0x7fffff;
  if (((x >> 23) & 0xff) == 0xff) return sign | 0x7c00 | (mant ? 0x200 : 0);
  if (exp >= 31) return sign | 0x7c00;
  if (exp <= 0) {
    if (exp < -10) return sign;
    mant |= 0x800000;
    int shift = 14 - exp;
    uint32_t h = mant >> shift;
    if ((mant >> (shift - 1)) & 1) ++h;
    return sign | static_cast<uint16_t>(h);
  }
  uint32_t h = (static_cast<uint32_t>(exp) << 10) | (mant >> 13);
  if (mant & 0x1000) ++h;  // round half up
  return sign | static_cast<uint16_t>(h);
}

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && std::equal(e.rbegin(), e.rend(), s.rbegin(), [](char a, char b) {
           return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
         });
}

}  // namespace

PointCache read_point_cache(const std::string& path) {
  const bool half = ends_with(path, ".pc16");
  if (!half && !ends_with(path, ".pc2")) throw_error(path, "expected a .pc16 or .pc2 file");
  std::string bytes = read_file(path);
  if (bytes.size() < 32) throw_error(path, "truncated header (" + std::to_string(bytes.size()) + " bytes, expected 32)");
  if (std::memcmp(bytes.data(), "POINTCACHE2\0", 12) != 0) throw_error(path, "bad signature (expected \"POINTCACHE2\")");
  PointCache pc;
  int32_t version, np, ns;
  std::memcpy(&version, bytes.data() + 12, 4);
  std::memcpy(&np, bytes.data() + 16, 4);
  std::memcpy(&pc.start, bytes.data() + 20, 4);
  std::memcpy(&pc.rate, bytes.data() + 24, 4);
  std::memcpy(&ns, bytes.data() + 28, 4);
  if (np <= 0 || ns < 0 || np > 50000000 || ns > 10000000)
    throw_error(path, "implausible header: points " + std::to_string(np) + ", samples " + std::to_string(ns));
  const size_t width = half ? 2 : 4;
  const size_t need = 32 + static_cast<size_t>(np) * ns * 3 * width;
  if (bytes.size() < need)
    throw_error(path, "truncated: " + std::to_string(bytes.size()) + " bytes, header says " + std::to_string(ns) +
                          " frames x " + std::to_string(np) + " points = " + std::to_string(need) + " bytes");
  pc.num_points = np;
  pc.num_frames = ns;
  const size_t n = static_cast<size_t>(np) * ns * 3;
  pc.xyz.resize(n);
  const char* d = bytes.data() + 32;
  if (half) {
    for (size_t i = 0; i < n; ++i) {
      uint16_t h;
      std::memcpy(&h, d + 2 * i, 2);
      pc.xyz[i] = half_to_float(h);
    }
  } else {
    if (n > 0) std::memcpy(pc.xyz.data(), d, n * 4);  // a cache of 0 frames has no pointers to copy
  }
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(pc.xyz[i]))
      throw_error(path, "frame " + std::to_string(i / (3 * static_cast<size_t>(np))) + ", point " +
                            std::to_string(i / 3 % static_cast<size_t>(np)) + ": NaN or infinite coordinate");
  return pc;
}

void write_point_cache(const std::string& path, const PointCache& pc) {
  const bool half = ends_with(path, ".pc16");
  if (pc.xyz.size() != static_cast<size_t>(pc.num_points) * pc.num_frames * 3)
    throw_error("write_point_cache " + path, "xyz size does not match points x frames x 3");
  std::string b("POINTCACHE2\0", 12);
  int32_t version = 1, np = pc.num_points, ns = pc.num_frames;
  b.append(reinterpret_cast<const char*>(&version), 4);
  b.append(reinterpret_cast<const char*>(&np), 4);
  b.append(reinterpret_cast<const char*>(&pc.start), 4);
  b.append(reinterpret_cast<const char*>(&pc.rate), 4);
  b.append(reinterpret_cast<const char*>(&ns), 4);
  for (float v : pc.xyz) {
    if (half) {
      uint16_t h = float_to_half(v);
      b.append(reinterpret_cast<const char*>(&h), 2);
    } else {
      b.append(reinterpret_cast<const char*>(&v), 4);
    }
  }
  write_file_atomic(path, b);
}

namespace {
// A field's numbers: a real numeric array, every value finite.
std::vector<double> numeric(const MatArray* v, const std::string& where) {
  if (!v) throw_error(where, "missing");
  if (!v->is_numeric())
    throw_error(where, "expected a numeric array (class " + std::to_string(static_cast<int>(v->cls)) + ")");
  if (v->complex) throw_error(where, "complex arrays are not supported");
  for (size_t i = 0; i < v->values.size(); ++i)
    if (!std::isfinite(v->values[i])) throw_error(where, "value " + std::to_string(i) + " is NaN or infinite");
  return v->values;
}
}  // namespace

Cloth3dInfo read_cloth3d_info(const std::string& path) {
  if (!fs::exists(path)) throw_error(path, "file not found");
  if (fs::is_directory(path)) throw_error(path, "is a directory (expected a MATLAB .mat file)");
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) throw_error(path, "cannot read the file size: " + ec.message());
  if (size == 0) throw_error(path, "the file is empty (0 bytes; expected a MATLAB .mat file with poses, shape, trans, outfit)");
  const std::vector<MatArray> vars = read_mat5(path);
  if (vars.empty()) throw_error(path, "a MATLAB .mat file without variables (expected poses, shape, trans, outfit)");
  // The fields either inside a struct "info" or as top-level variables.
  const MatArray* info = nullptr;
  for (const auto& v : vars)
    if (v.name == "info" && v.cls == MatClass::Struct) info = &v;
  if (info && info->numel() == 0) throw_error(path + ": variable 'info'", "an empty struct array (expected 1 x 1)");
  auto field = [&](const char* name) -> const MatArray* {
    if (info) return info->field(name, 0);
    for (const auto& v : vars)
      if (v.name == name) return &v;
    return nullptr;
  };
  Cloth3dInfo out;
  const MatArray* poses = field("poses");
  if (!poses) throw_error(path, "field 'poses' missing (expected a 72 x F array)");
  std::vector<double> p = numeric(poses, path + ": field 'poses'");
  if (poses->dims.size() != 2 || (poses->dims[0] != 72 && poses->dims[1] != 72))
    throw_error(path + ": field 'poses'", "expected shape (72, F), got " + poses->dims_string());
  const bool rows72 = poses->dims[0] == 72;
  const size_t frames = rows72 ? poses->dims[1] : poses->dims[0];
  if (frames > static_cast<size_t>(std::numeric_limits<int>::max() / 72))
    throw_error(path + ": field 'poses'", "too many frames: " + std::to_string(frames));
  out.num_frames = static_cast<int>(frames);
  out.poses.resize(static_cast<size_t>(out.num_frames) * 72);
  for (int fr = 0; fr < out.num_frames; ++fr)
    for (int k = 0; k < 72; ++k)  // column-major storage
      out.poses[fr * 72 + k] = static_cast<float>(rows72 ? p[k + 72 * fr] : p[fr + out.num_frames * k]);
  const MatArray* shape = field("shape");
  if (!shape) throw_error(path, "field 'shape' missing (expected 10 betas)");
  std::vector<double> s = numeric(shape, path + ": field 'shape'");
  if (s.size() < 10) throw_error(path + ": field 'shape'", "expected 10 values, got " + std::to_string(s.size()));
  for (int k = 0; k < 10; ++k) out.shape.push_back(static_cast<float>(s[k]));
  const MatArray* trans = field("trans");
  if (!trans) throw_error(path, "field 'trans' missing (expected a 3 x F array)");
  std::vector<double> t = numeric(trans, path + ": field 'trans'");
  if (t.size() != static_cast<size_t>(3) * out.num_frames || trans->dims.size() != 2)
    throw_error(path + ": field 'trans'", "expected shape (3, " + std::to_string(out.num_frames) + "), got " + trans->dims_string());
  const bool rows3 = trans->dims[0] == 3;
  out.trans.resize(t.size());
  for (int fr = 0; fr < out.num_frames; ++fr)
    for (int k = 0; k < 3; ++k) out.trans[fr * 3 + k] = static_cast<float>(rows3 ? t[k + 3 * fr] : t[fr + out.num_frames * k]);
  if (const MatArray* g = field("gender")) {
    std::vector<double> gv = numeric(g, path + ": field 'gender'");
    // CLOTH3D writes 0 (female) or 1 (male); anything else (a NaN, 1e300: converting those to int
    // is undefined behaviour, as the fuzzer found) is a corrupt file.
    if (!gv.empty()) {
      if (gv[0] != 0.0 && gv[0] != 1.0) {
        char got[32];
        std::snprintf(got, sizeof got, "%.6g", gv[0]);
        throw_error(path + ": field 'gender'", std::string("expected 0 (female) or 1 (male), got ") + got);
      }
      out.gender = static_cast<int>(gv[0]);
    }
  }
  const MatArray* outfit = field("outfit");
  if (!outfit || outfit->cls != MatClass::Struct) throw_error(path, "field 'outfit' missing or not a struct of garments");
  out.garments = outfit->fields;
  if (out.garments.empty()) throw_error(path + ": field 'outfit'", "no garments");
  return out;
}

void write_cloth3d_info(const std::string& path, const Cloth3dInfo& in) {
  fs::create_directories(fs::path(path).parent_path().empty() ? "." : fs::path(path).parent_path());
  std::vector<double> poses(in.poses.size()), trans(in.trans.size()), shape(in.shape.begin(), in.shape.end());
  for (int fr = 0; fr < in.num_frames; ++fr) {
    for (int k = 0; k < 72; ++k) poses[k + 72 * fr] = in.poses[fr * 72 + k];
    for (int k = 0; k < 3; ++k) trans[k + 3 * fr] = in.trans[fr * 3 + k];
  }
  const size_t nf = static_cast<size_t>(in.num_frames);
  std::vector<MatArray> garments;
  for (size_t k = 0; k < in.garments.size(); ++k)
    garments.push_back(MatArray::make_struct({"fabric"}, {MatArray::from_text("cotton")}));
  MatArray info = MatArray::make_struct(
      {"poses", "shape", "trans", "gender", "outfit"},
      {MatArray::from_doubles(poses, {72, nf}), MatArray::from_doubles(shape, {shape.size(), 1}),
       MatArray::from_doubles(trans, {3, nf}), MatArray::from_doubles({static_cast<double>(in.gender)}, {1, 1}),
       MatArray::make_struct(in.garments, std::move(garments))});
  info.name = "info";
  write_mat5(path, {info});
}

void import_cloth3d(const ImportCloth3dOptions& opt, JobContext* ctx) {
  if (opt.every < 1) throw_error("import-cloth3d --every", "expected >= 1");
  if (!fs::is_directory(opt.src)) throw_error(opt.src, "not a folder");
  std::vector<fs::path> seqs;
  if (fs::exists(fs::path(opt.src) / "info.mat")) {
    seqs.push_back(opt.src);
  } else {
    for (const auto& e : fs::directory_iterator(opt.src))
      if (e.is_directory() && fs::exists(e.path() / "info.mat")) seqs.push_back(e.path());
    std::sort(seqs.begin(), seqs.end());
  }
  if (seqs.empty()) throw_error(opt.src, "no CLOTH3D sequence folders (with info.mat) found");
  if (opt.max_sequences > 0 && static_cast<int>(seqs.size()) > opt.max_sequences) seqs.resize(opt.max_sequences);
  fs::create_directories(opt.out);
  DatasetInfo di;
  di.split = "cloth3d";
  di.seed = opt.seed;
  di.generator = "import-cloth3d";
  di.config_json = nlohmann::json{{"src", opt.src}, {"every", opt.every}}.dump();
  long done = 0;
  for (const auto& seq : seqs) {
    if (ctx) ctx->check_cancelled();
    const std::string info_path = (seq / "info.mat").string();
    Cloth3dInfo info = read_cloth3d_info(info_path);
    OutfitData o;
    o.id = seq.filename().string();
    o.body_path = "smpl";
    std::string cls;
    std::vector<PointCache> caches;
    nlohmann::json params;
    params["source"] = "cloth3d";
    params["gender"] = info.gender;
    params["garments"] = info.garments;
    for (const auto& g : info.garments) {
      TriMesh m = read_obj((seq / (g + ".obj")).string());
      std::string cache_path = (seq / (g + ".pc16")).string();
      if (!fs::exists(cache_path)) cache_path = (seq / (g + ".pc2")).string();
      if (!fs::exists(cache_path))
        throw_error((seq / g).string(), "no vertex cache (" + g + ".pc16 or " + g + ".pc2)");
      PointCache pc = read_point_cache(cache_path);
      if (pc.num_points != m.num_vertices())
        throw_error(cache_path, std::to_string(pc.num_points) + " points, but " + g + ".obj has " +
                                    std::to_string(m.num_vertices()) + " vertices");
      const int first = o.rest.num_vertices();
      for (int32_t f : m.faces) o.rest.faces.push_back(f + first);
      o.rest.vertices.insert(o.rest.vertices.end(), m.vertices.begin(), m.vertices.end());
      o.pieces.push_back({g, first, m.num_vertices()});
      std::string lower = g;
      for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      cls += (cls.empty() ? "" : "+") + lower;
      caches.push_back(std::move(pc));
    }
    o.garment_class = cls;
    o.params_json = params.dump();
    int frames = info.num_frames;
    for (const auto& c : caches) frames = std::min(frames, c.num_frames);
    if (frames < info.num_frames)
      log_warning(seq.string(), ": vertex caches have ", frames, " frames, info.mat ", info.num_frames, "; using ", frames);
    for (int fr = 0; fr < frames; fr += opt.every) {
      PoseSampleData s;
      std::copy(info.poses.begin() + 72 * fr, info.poses.begin() + 72 * fr + 72, s.pose.begin());
      std::copy(info.shape.begin(), info.shape.begin() + 10, s.betas.begin());
      std::copy(info.trans.begin() + 3 * fr, info.trans.begin() + 3 * fr + 3, s.trans.begin());
      for (const auto& c : caches) {
        const float* p = &c.xyz[static_cast<size_t>(fr) * c.num_points * 3];
        for (int v = 0; v < c.num_points; ++v)
          for (int k = 0; k < 3; ++k) s.vertices.push_back(p[3 * v + k] + s.trans[k]);
      }
      s.points = sample_surface(s.vertices, o.rest.faces, kDatasetPoints, opt.seed * 1000003ull + done * 7919ull + fr);
      s.sequence = "cloth3d";
      o.samples.push_back(std::move(s));
    }
    if (o.samples.empty()) throw_error(seq.string(), "no frames");
    write_outfit(opt.out, o);
    di.outfit_ids.push_back(o.id);
    ++done;
    if (ctx) ctx->report(done, static_cast<long>(seqs.size()), 0.0, o.id);
  }
  write_dataset_info(opt.out, di);
}

}  // namespace pd
