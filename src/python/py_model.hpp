#pragma once
// What seegrasp.Model holds: the model, shared with the controllers made from it, and an
// inference session for Model.predict made at the first call.
//
// Threading: predict() may run without the GIL while other threads call the others; the mutex
// keeps the session to one caller at a time. An edit (Model.setup = ...) replaces the model by a
// copy when a controller shares it, so a running controller never sees its model change.
#include <pybind11/pybind11.h>

#include <functional>
#include <memory>
#include <mutex>

#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/model.hpp"

namespace seegrasp::python {

class PyModel {
 public:
  explicit PyModel(nn::Model model);

  // The model as it is now (the caller shares it: later edits do not change it).
  std::shared_ptr<const nn::Model> shared() const;
  // For reads from a thread that holds the GIL (edits need it too).
  const nn::Model& get() const { return *model_; }
  // Applies `change` to the model (a copy of it, when it is shared) and drops the session.
  void edit(const std::function<void(nn::Model&)>& change);
  // Both branches and the head on one pair (InferenceSession::predict_pair). Throws as it does.
  // Every raw output: [vx, vy, vz, width], and the yaw rate's for a model with one.
  std::vector<float> predict(const nn::ImageView& current, const nn::ImageView& target,
                             int threads);

 private:
  mutable std::mutex mutex_;
  std::shared_ptr<nn::Model> model_;
  std::unique_ptr<nn::InferenceSession> session_;
  int session_threads_ = 0;
};

// The setup as Model.setup and Controller.setup show it (bind_nn.cpp).
pybind11::dict setup_dict(const nn::ModelSetup& setup);

}  // namespace seegrasp::python
