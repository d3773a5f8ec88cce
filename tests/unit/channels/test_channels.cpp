// The channel definitions: topic names, the schemas' FileDescriptorSets (self-contained,
// dependencies first, buildable in an empty pool as a reader of the file does it), the foxglove
// messages' names and field numbers as published, and the arm's frames against its kinematics.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "foxglove/FrameTransforms.pb.h"
#include "teleop/channels/channels.hpp"
#include "teleop/channels/channels.pb.h"

namespace teleop::channels {
namespace {

namespace gp = google::protobuf;

TEST(Channels, TopicNames) {
  EXPECT_EQ(topic(Side::kMaster, Stream::kState), "/master/state");
  EXPECT_EQ(topic(Side::kMaster, Stream::kStep), "/master/step");
  EXPECT_EQ(topic(Side::kSlave, Stream::kTf), "/slave/tf");
  EXPECT_EQ(topic(Side::kSlave, Stream::kSafety), "/slave/safety");
  EXPECT_EQ(topic(Side::kMaster, Stream::kExternal), "/master/external");
  EXPECT_STREQ(link_topic_sent_by(Side::kMaster), "/link/forward");
  EXPECT_STREQ(link_topic_received_by(Side::kMaster), "/link/backward");
  EXPECT_STREQ(direction_received_by(Side::kSlave), "forward");
}

// Builds the set in an empty pool, file by file, as MCAP readers do: fails if a dependency
// comes after its user or is missing.
const gp::Descriptor* build(const std::string& bytes, const std::string& name,
                            gp::DescriptorPool* pool, std::vector<std::string>* files) {
  gp::FileDescriptorSet set;
  EXPECT_TRUE(set.ParseFromString(bytes));
  for (const gp::FileDescriptorProto& f : set.file()) {
    files->push_back(f.name());
    EXPECT_NE(pool->BuildFile(f), nullptr) << f.name();
  }
  return pool->FindMessageTypeByName(name);
}

TEST(Channels, DescriptorSetIsSelfContainedDependenciesFirst) {
  gp::DescriptorPool pool;
  std::vector<std::string> files;
  const gp::Descriptor* d = build(descriptor_set(foxglove::FrameTransforms::descriptor()),
                                  kFrameTransformsSchema, &pool, &files);
  ASSERT_NE(d, nullptr);
  const std::vector<std::string> want = {
      "foxglove/Quaternion.proto", "foxglove/Vector3.proto", "google/protobuf/timestamp.proto",
      "foxglove/FrameTransform.proto", "foxglove/FrameTransforms.proto"};
  EXPECT_EQ(files, want);
  for (const gp::Descriptor* ours : {JointState::descriptor(), SafetyEvent::descriptor(),
                                     LinkSample::descriptor(), ExternalInput::descriptor()}) {
    const std::string name = ours->full_name();
    gp::DescriptorPool p;
    std::vector<std::string> f;
    const gp::Descriptor* m = build(descriptor_set(ours), name, &p, &f);
    EXPECT_NE(m, nullptr) << name;
    EXPECT_TRUE(name == kJointStateSchema || name == kSafetyEventSchema ||
                name == kLinkSampleSchema || name == kExternalInputSchema)
        << name;
    EXPECT_EQ(f, std::vector<std::string>{"teleop/channels/channels.proto"});
  }
}

// The published definitions' names and numbers (foxglove/schemas, schemas/proto/foxglove).
TEST(Channels, FoxgloveSchemasAsPublished) {
  const gp::Descriptor* ft = foxglove::FrameTransform::descriptor();
  EXPECT_EQ(ft->full_name(), "foxglove.FrameTransform");
  EXPECT_EQ(ft->file()->name(), "foxglove/FrameTransform.proto");
  struct F {
    const char* name;
    int number;
    const char* type;
  };
  for (const F& f : {F{"timestamp", 1, "google.protobuf.Timestamp"}, F{"parent_frame_id", 2, ""},
                     F{"child_frame_id", 3, ""}, F{"translation", 4, "foxglove.Vector3"},
                     F{"rotation", 5, "foxglove.Quaternion"}}) {
    const gp::FieldDescriptor* fd = ft->FindFieldByName(f.name);
    ASSERT_NE(fd, nullptr) << f.name;
    EXPECT_EQ(fd->number(), f.number) << f.name;
    if (*f.type) {
      EXPECT_EQ(fd->message_type()->full_name(), f.type);
    }
  }
  const gp::FieldDescriptor* ts =
      foxglove::FrameTransforms::descriptor()->FindFieldByName("transforms");
  ASSERT_NE(ts, nullptr);
  EXPECT_EQ(ts->number(), 1);
  EXPECT_TRUE(ts->is_repeated());
  int n = 1;
  for (const char* c : {"x", "y", "z"})
    EXPECT_EQ(foxglove::Vector3::descriptor()->FindFieldByName(c)->number(), n++);
  n = 1;
  for (const char* c : {"x", "y", "z", "w"})
    EXPECT_EQ(foxglove::Quaternion::descriptor()->FindFieldByName(c)->number(), n++);
}

// Applies a transform (rotation then translation) to a point: p' = t + R p.
struct P {
  double x, y, z;
};
P apply(const foxglove::FrameTransform& t, P p) {
  const double qx = t.rotation().x(), qy = t.rotation().y(), qz = t.rotation().z(),
               qw = t.rotation().w();
  // v' = v + 2 w (u x v) + 2 u x (u x v), u = (qx, qy, qz)
  const double cx = qy * p.z - qz * p.y, cy = qz * p.x - qx * p.z, cz = qx * p.y - qy * p.x;
  const double dx = qy * cz - qz * cy, dy = qz * cx - qx * cz, dz = qx * cy - qy * cx;
  return {p.x + 2 * (qw * cx + dx) + t.translation().x(),
          p.y + 2 * (qw * cy + dy) + t.translation().y(),
          p.z + 2 * (qw * cz + dz) + t.translation().z()};
}

TEST(Channels, ArmFramesMatchThePlanarKinematics) {
  const double q[2] = {0.3, -0.7}, l[2] = {0.4, 0.3};
  foxglove::FrameTransforms tf;
  arm_transforms(Side::kSlave, 2, q, l, 1'234'567'890'123u, &tf);
  ASSERT_EQ(tf.transforms_size(), 4);
  EXPECT_EQ(tf.transforms(0).parent_frame_id(), "world");
  EXPECT_EQ(tf.transforms(0).child_frame_id(), "slave/base");
  EXPECT_EQ(tf.transforms(1).child_frame_id(), "slave/link1");
  EXPECT_EQ(tf.transforms(2).parent_frame_id(), "slave/link1");
  EXPECT_EQ(tf.transforms(2).child_frame_id(), "slave/link2");
  EXPECT_EQ(tf.transforms(3).child_frame_id(), "slave/tip");
  EXPECT_EQ(tf.transforms(3).timestamp().seconds(), 1234);
  EXPECT_EQ(tf.transforms(3).timestamp().nanos(), 567'890'123);
  // The tip in the base frame, by chaining tip -> link2 -> link1 -> base.
  P p{0, 0, 0};
  for (int i = 3; i >= 1; --i) p = apply(tf.transforms(i), p);
  EXPECT_NEAR(p.x, l[0] * std::cos(q[0]) + l[1] * std::cos(q[0] + q[1]), 1e-12);
  EXPECT_NEAR(p.y, l[0] * std::sin(q[0]) + l[1] * std::sin(q[0] + q[1]), 1e-12);
  EXPECT_NEAR(p.z, 0.0, 1e-12);
  // In the world: the arm's y is up (world z), its base at y = -kBaseOffsetM (the slave).
  const P w = apply(tf.transforms(0), p);
  EXPECT_NEAR(w.x, p.x, 1e-12);
  EXPECT_NEAR(w.z, p.y, 1e-12);
  EXPECT_NEAR(w.y, -kBaseOffsetM, 1e-12);
  foxglove::FrameTransforms tm;
  arm_transforms(Side::kMaster, 2, q, l, 0, &tm);
  EXPECT_NEAR(tm.transforms(0).translation().y(), kBaseOffsetM, 0.0);
}

}  // namespace
}  // namespace teleop::channels
