// Fuzz target for transfer functions from text (built twice on two corpora: the project's JSON and
// ParaView's exported colour maps, one parser detecting the form from the content): an InputError
// naming the source, or a function the renderer can use on any data range.
#include <cmath>
#include <cstdint>
#include <string>

#include "common/model/transfer_function.h"
#include "fuzz_support.h"

using namespace tessera;

namespace {
void checkUsable(TransferFunction tf, double smin, double smax) {
  tf.resolveRange(smin, smax);
  if (tf.color.empty() || tf.opacity.empty()) fuzz::finding("a transfer function without points");
  for (size_t i = 1; i < tf.opacity.size(); ++i)
    if (!(tf.opacity[i - 1].s <= tf.opacity[i].s))
      fuzz::finding("opacity points not sorted after resolveRange");
  for (double s : {smin, smax, 0.5 * (smin + smax), smin - 1, smax + 1}) {
    const double a = tf.alphaAt(s);
    const glm::dvec3 c = tf.colorAt(s);
    if (!(a >= 0 && a <= 1)) fuzz::finding("alphaAt(" + std::to_string(s) + ") = " + std::to_string(a));
    for (int k = 0; k < 3; ++k)
      if (!(c[k] >= 0 && c[k] <= 1)) fuzz::finding("colorAt(" + std::to_string(s) + ") out of [0, 1]");
  }
  for (double k : tf.opacityKnots())
    if (!std::isfinite(k)) fuzz::finding("a non-finite opacity knot");
  if (!(tf.dt >= 0) || !std::isfinite(tf.dt)) fuzz::finding("dt " + std::to_string(tf.dt));
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string source = "fuzz-tf.json";
  TransferFunction tf;
  if (!fuzz::expectInputError(
          source, [&] { tf = TransferFunction::fromJson(std::string(fuzz::text(data, size)), source); }))
    return 0;
  checkUsable(tf, 0.0, 1.0);
  checkUsable(tf, -3.5, 1e6);
  checkUsable(tf, 2.0, 2.0);  // a constant field
  return 0;
}
