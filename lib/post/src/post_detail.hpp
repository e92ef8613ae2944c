#pragma once
// Factories of the post-processing steps, one per source file, registered in register_post_steps.cpp.

#include <memory>

#include "surfrec/config/param_reader.hpp"
#include "surfrec/post/post_step.hpp"

namespace surfrec::post::detail {

std::unique_ptr<PostStep> make_laplacian(config::ParamReader& reader);
std::unique_ptr<PostStep> make_taubin(config::ParamReader& reader);
std::unique_ptr<PostStep> make_decimate(config::ParamReader& reader);
std::unique_ptr<PostStep> make_cleanup(config::ParamReader& reader);
std::unique_ptr<PostStep> make_transfer_attributes(config::ParamReader& reader);
std::unique_ptr<PostStep> make_mc_cleanup(config::ParamReader& reader);
std::unique_ptr<PostStep> make_barnacles(config::ParamReader& reader);
std::unique_ptr<PostStep> make_normals(config::ParamReader& reader);
std::unique_ptr<PostStep> make_clip_box(config::ParamReader& reader);
std::unique_ptr<PostStep> make_quads(config::ParamReader& reader);

}  // namespace surfrec::post::detail
