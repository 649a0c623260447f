#pragma once
// How an inference session stores the network head's weights (the model file stays float32).
// bf16 halves the memory traffic of the memory-bound head, int8 (one float scale per output row,
// each weight rounded to the nearest of 255 levels) quarters it; their accuracy cost on a trained
// model is in docs/network.md. The branch, the cached target half, the activations and all
// accumulation stay float32 whatever the precision. C++17, so that control's headers may use it.
#include <string_view>

namespace seegrasp::nn {

enum class HeadPrecision { F32, Bf16, Int8 };

// "f32", "bf16", "int8".
std::string_view head_precision_name(HeadPrecision precision);
// The inverse; throws ConfigError naming `what` and the accepted names:
// `ControllerConfig.head_precision = "fp16": expected f32, bf16 or int8`.
HeadPrecision parse_head_precision(std::string_view name, std::string_view what);

}  // namespace seegrasp::nn
