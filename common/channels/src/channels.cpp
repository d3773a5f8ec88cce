// Topic names, schemas and the arms' frames (channels.hpp).
#include "teleop/channels/channels.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>

#include <cmath>
#include <set>
#include <stdexcept>

#include "foxglove/FrameTransforms.pb.h"

namespace teleop::channels {
namespace {

namespace gp = google::protobuf;

void add_file(const gp::FileDescriptor* file, std::set<std::string>* seen,
              gp::FileDescriptorSet* set) {
  if (!seen->insert(file->name()).second) return;
  for (int i = 0; i < file->dependency_count(); ++i) add_file(file->dependency(i), seen, set);
  file->CopyTo(set->add_file());  // after its dependencies
}

const char* stream_name(Stream s) {
  switch (s) {
    case Stream::kStep:
      return "step";
    case Stream::kState:
      return "state";
    case Stream::kTf:
      return "tf";
    case Stream::kSafety:
      return "safety";
    case Stream::kExternal:
      return "external";
  }
  return "?";
}

void set_stamp(foxglove::FrameTransform* t, std::uint64_t stamp_ns) {
  t->mutable_timestamp()->set_seconds(static_cast<std::int64_t>(stamp_ns / 1'000'000'000u));
  t->mutable_timestamp()->set_nanos(static_cast<std::int32_t>(stamp_ns % 1'000'000'000u));
}

}  // namespace

std::string topic(Side side, Stream stream) {
  return std::string("/") + to_string(side) + "/" + stream_name(stream);
}

std::string descriptor_set(const gp::Descriptor* message) {
  if (!message) throw std::invalid_argument("descriptor_set: no message");
  gp::FileDescriptorSet set;
  std::set<std::string> seen;
  add_file(message->file(), &seen, &set);
  return set.SerializeAsString();
}

std::string frame_id(Side side, std::string_view name) {
  return std::string(to_string(side)) + "/" + std::string(name);
}

void arm_transforms(Side side, int dof, const double* q, const double* length_m,
                    std::uint64_t stamp_ns, foxglove::FrameTransforms* out) {
  out->Clear();
  auto add = [&](const std::string& parent, const std::string& child) {
    foxglove::FrameTransform* t = out->add_transforms();
    set_stamp(t, stamp_ns);
    t->set_parent_frame_id(parent);
    t->set_child_frame_id(child);
    t->mutable_rotation()->set_w(1.0);  // identity unless set below
    return t;
  };
  // The base: the arm's plane vertical (+90 degrees about world x), apart along world y.
  foxglove::FrameTransform* base = add(kWorldFrame, frame_id(side, "base"));
  base->mutable_translation()->set_y(side == Side::kMaster ? kBaseOffsetM : -kBaseOffsetM);
  base->mutable_rotation()->set_x(std::sqrt(0.5));
  base->mutable_rotation()->set_w(std::sqrt(0.5));
  std::string parent = frame_id(side, "base");
  for (int j = 0; j < dof; ++j) {
    const std::string child = frame_id(side, "link" + std::to_string(j + 1));
    foxglove::FrameTransform* t = add(parent, child);
    if (j > 0) t->mutable_translation()->set_x(length_m[j - 1]);
    t->mutable_rotation()->set_z(std::sin(0.5 * q[j]));
    t->mutable_rotation()->set_w(std::cos(0.5 * q[j]));
    parent = child;
  }
  foxglove::FrameTransform* tip = add(parent, frame_id(side, "tip"));
  if (dof > 0) tip->mutable_translation()->set_x(length_m[dof - 1]);
}

}  // namespace teleop::channels
