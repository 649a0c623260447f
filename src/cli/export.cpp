// `seegrasp export`: a model file out in another format (ONNX), for other runtimes.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "command.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/onnx_export/onnx_export.hpp"

namespace seegrasp::cli {
namespace {

struct ExportOptions {
  std::filesystem::path model, onnx;
  onnx_export::OnnxExportOptions onnx_options;
};

void run_export(const ExportOptions& o) {
  o.onnx_options.validate();
  const nn::Model model = nn::load_model(o.model);
  onnx_export::export_onnx(model, o.onnx, o.onnx_options);
  const nn::Architecture& a = model.architecture;
  std::printf(
      "%s: ONNX opset %d, inputs current and target [%s, %d, %d, %d] float32 (NCHW, "
      "normalised), output raw [%s, 4]; %lld parameters\n",
      o.onnx.c_str(), o.onnx_options.opset,
      o.onnx_options.batch > 0 ? std::to_string(o.onnx_options.batch).c_str() : "batch",
      a.input_channels(), a.input_size, a.input_size,
      o.onnx_options.batch > 0 ? std::to_string(o.onnx_options.batch).c_str() : "batch",
      static_cast<long long>(a.parameter_count()));
}

}  // namespace

void add_export_command(CLI::App& app) {
  auto o = std::make_shared<ExportOptions>();
  auto* cmd = app.add_subcommand(
      "export",
      "Write a model as ONNX for other runtimes: both branches (shared weights) and the head, "
      "inputs current and target as normalised NCHW float32, output the 4 raw values; the "
      "layout, the normalisation and the model's metadata (setup, label ranges) are in the "
      "file's metadata_props (docs/python.md, \"ONNX export\")");
  cmd->add_option("--model", o->model, "Model file (.safetensors, from seegrasp train)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--onnx", o->onnx, "ONNX file to write (replaced atomically)")->required();
  cmd->add_option("--opset", o->onnx_options.opset, "ONNX operator set, 13..17 (default 13)")
      ->check(CLI::Range(13, 17));
  cmd->add_option("--batch", o->onnx_options.batch,
                  "Fixed batch size of the inputs; 0 = symbolic, any size at run time "
                  "(default 0)")
      ->check(CLI::Range(0, 65536));
  cmd->callback([o] { run_export(*o); });
}

}  // namespace seegrasp::cli
