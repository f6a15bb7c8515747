#include "core/io/npy_tensor.h"

#include <cstring>

#include "core/util/error.h"

namespace pd {

torch::Tensor npy_to_tensor(const NpyArray& a, const std::string& where) {
  std::vector<int64_t> shape = a.shape;
  auto make = [&](torch::ScalarType t) {
    int64_t n = 1, nbytes = 0;
    for (int64_t d : shape)
      if (d < 0 || __builtin_mul_overflow(n, d, &n)) throw_error(where, "invalid shape " + a.shape_string());
    if (__builtin_mul_overflow(n, static_cast<int64_t>(torch::elementSize(t)), &nbytes) ||
        static_cast<uint64_t>(nbytes) > a.data.size())
      throw_error(where, "array " + a.shape_string() + " holds " + std::to_string(a.data.size()) +
                             " bytes, fewer than its shape needs");
    torch::Tensor out = torch::empty(shape, torch::TensorOptions().dtype(t));
    if (out.numel() > 0) std::memcpy(out.data_ptr(), a.data.data(), static_cast<size_t>(out.nbytes()));
    return out;
  };
  const std::string& d = a.dtype;
  if (d == "<f4") return make(torch::kFloat32);
  if (d == "<f8") return make(torch::kFloat64);
  if (d == "<i4") return make(torch::kInt32);
  if (d == "<i8") return make(torch::kInt64);
  if (d == "<i2") return make(torch::kInt16);
  if (d == "|i1") return make(torch::kInt8);
  if (d == "|u1") return make(torch::kUInt8);
  if (d == "|b1") return make(torch::kBool);
  if (d == "<u2" || d == "<u4" || d == "<u8") {
    std::vector<int64_t> v = a.to_ints();
    return torch::tensor(v, torch::kInt64).reshape(shape);
  }
  throw_error(where, "dtype '" + d + "' is not a numeric array (expected float32/float64 or an integer type)");
}

NpyArray tensor_to_npy(const torch::Tensor& t) {
  torch::Tensor c = t.detach().to(torch::kCPU).contiguous();
  NpyArray a;
  switch (c.scalar_type()) {
    case torch::kFloat32: a.dtype = "<f4"; break;
    case torch::kFloat64: a.dtype = "<f8"; break;
    case torch::kInt32: a.dtype = "<i4"; break;
    case torch::kInt64: a.dtype = "<i8"; break;
    case torch::kInt16: a.dtype = "<i2"; break;
    case torch::kInt8: a.dtype = "|i1"; break;
    case torch::kUInt8: a.dtype = "|u1"; break;
    case torch::kBool: a.dtype = "|b1"; break;
    default: throw_error("tensor_to_npy", std::string("unsupported tensor dtype ") + std::string(c.dtype().name()));
  }
  a.shape.assign(c.sizes().begin(), c.sizes().end());
  a.data.assign(static_cast<const char*>(c.data_ptr()), static_cast<size_t>(c.nbytes()));
  return a;
}

}  // namespace pd
