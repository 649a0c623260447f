#pragma once
// What a training step multiplies in (TrainingOptions::precision, `seegrasp train --precision`).
// fp32: every product in float32. bf16 (mixed precision, CPUs with AVX-512 BF16 only): the
// convolutions' and the head's matrix products (forward, input and weight gradients) round both
// operands to bfloat16 (8 significant bits) and sum the exact products in float32; the weights,
// the gradients they are summed into, the optimiser's state, the activations, the loss and every
// other step stay float32, so the model file is float32 either way. Its accuracy against fp32
// training is in docs/training.md. C++17.
#include <string_view>

namespace seegrasp::nn {

enum class TrainingPrecision { F32, Bf16 };

// "fp32", "bf16".
std::string_view training_precision_name(TrainingPrecision precision);
// The inverse; throws ConfigError naming `what` and the accepted names:
// `trainer.precision = "fp16": expected fp32 or bf16`.
TrainingPrecision parse_training_precision(std::string_view name, std::string_view what);
// Whether this CPU (with the kernel copy in use, kernels.hpp) runs `precision`: fp32 always,
// bf16 where the CPU has AVX-512 BF16.
bool training_precision_supported(TrainingPrecision precision);
// The fastest precision this CPU supports: bf16 where it has AVX-512 BF16, else fp32.
TrainingPrecision fastest_training_precision();

}  // namespace seegrasp::nn
