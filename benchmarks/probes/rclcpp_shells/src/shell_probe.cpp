// Benchmark probe, not a product node (README.md beside this file): the controllers'
// per-message shells in rclcpp, to measure what compiled node shells would cost per
// step in the same graph as the Python nodes.
//   shell_probe stabilizer --ros-args ...: subscribe /joint_states and /odom, check
//     them, pair them by stamp, publish /desired_velocity with the state's stamp, v_d = 0;
//   shell_probe tracker --ros-args ...: subscribe those and /desired_velocity, check
//     and pair the three by stamp, publish /effort_controller/commands, zero effort;
//   shell_probe both --ros-args ...: the two in one process on one executor.
// Zero stands in for the laws, whose compiled cost is ~1 us per call (results/perf.md,
// the numba closed loop): the robot is held where it is.
#include <chrono>
#include <cstdio>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "nav_msgs/msg/odometry.hpp"
#include "nh_msgs/msg/reduced_velocity_stamped.hpp"
#include "rclcpp/rclcpp.hpp"
#include "sensor_msgs/msg/joint_state.hpp"
#include "std_msgs/msg/float64_multi_array.hpp"

using JointState = sensor_msgs::msg::JointState;
using Odometry = nav_msgs::msg::Odometry;
using Velocity = nh_msgs::msg::ReducedVelocityStamped;
using Efforts = std_msgs::msg::Float64MultiArray;

namespace {
int64_t stamp_ns(const builtin_interfaces::msg::Time & t) {
  return static_cast<int64_t>(t.sec) * 1000000000LL + t.nanosec;
}
bool all_finite(const std::vector<double> & v) {
  for (double a : v) {
    if (!std::isfinite(a)) {return false;}
  }
  return true;
}
}  // namespace

// The state input both controllers share: /joint_states and /odom checked and their
// stamps kept for pairing; a derived shell publishes once every input has one stamp.
class ControllerShell : public rclcpp::Node {
public:
  explicit ControllerShell(const std::string & name)
  : Node(name), qos_(declare_parameter<int>("qos_depth", 10)) {
    r_ = declare_parameter<int>("probe_r", 2);
    summary_ = declare_parameter<std::string>("summary_file", "");
    if (declare_parameter<std::string>("qos_reliability", "reliable") == "best_effort") {
      qos_.best_effort();
    } else {
      qos_.reliable();
    }
    js_sub_ = create_subscription<JointState>(
      "joint_states", qos_, [this](JointState::ConstSharedPtr m) {on_joint_state(*m);});
    od_sub_ = create_subscription<Odometry>(
      "odom", qos_, [this](Odometry::ConstSharedPtr m) {on_odometry(*m);});
  }

  ~ControllerShell() override {
    if (summary_.empty()) {return;}
    std::ofstream f(summary_);
    f << "{\"node\": \"" << get_name() << "\", \"probe\": \"rclcpp_shell\", \"published\": "
      << published_ << ", \"rejected\": " << rejected_ << "}\n";
  }

protected:
  // Publish for the current stamp if every input has it (called after each input).
  virtual void maybe_publish() = 0;

  // The stamp all state inputs agree on and that was not used yet, else -1.
  int64_t fresh_state_stamp() const {
    return js_stamp_ == od_stamp_ && js_stamp_ > last_used_ ? js_stamp_ : -1;
  }

  rclcpp::QoS qos_;
  int64_t r_;
  int64_t last_used_ = -1;
  builtin_interfaces::msg::Time stamp_;
  uint64_t published_ = 0, rejected_ = 0;

private:
  void on_joint_state(const JointState & m) {
    const size_t n = m.name.size();
    if (m.position.size() != n || m.velocity.size() != n || !all_finite(m.position) ||
      !all_finite(m.velocity))
    {
      ++rejected_;
      return;
    }
    js_stamp_ = stamp_ns(m.header.stamp);
    maybe_publish();
  }

  void on_odometry(const Odometry & m) {
    const auto & p = m.pose.pose.position;
    const auto & q = m.pose.pose.orientation;
    const double norm2 = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || std::abs(norm2 - 1.0) > 1e-6) {
      ++rejected_;
      return;
    }
    od_stamp_ = stamp_ns(m.header.stamp);
    stamp_ = m.header.stamp;
    maybe_publish();
  }

  std::string summary_;
  int64_t js_stamp_ = -1, od_stamp_ = -2;
  rclcpp::Subscription<JointState>::SharedPtr js_sub_;
  rclcpp::Subscription<Odometry>::SharedPtr od_sub_;
};

class StabilizerProbe : public ControllerShell {
public:
  StabilizerProbe()
  : ControllerShell("kinematic_stabilizer") {
    out_.system = declare_parameter<std::string>("system", "two_wheel");
    out_.law = "probe_zero";
    out_.header.frame_id = "base_link";
    out_.v_d.assign(r_, 0.0);
    out_.vdot_d.assign(r_, 0.0);
    pub_ = create_publisher<Velocity>("desired_velocity", qos_);
  }

private:
  void maybe_publish() override {
    const int64_t stamp = fresh_state_stamp();
    if (stamp < 0) {return;}
    last_used_ = stamp;
    out_.header.stamp = stamp_;
    out_.status = Velocity::STATUS_OK;
    pub_->publish(out_);
    ++published_;
  }

  Velocity out_;
  rclcpp::Publisher<Velocity>::SharedPtr pub_;
};

class TrackerProbe : public ControllerShell {
public:
  TrackerProbe()
  : ControllerShell("adaptive_tracker") {
    out_.data.assign(declare_parameter<int>("probe_p", 2), 0.0);
    pub_ = create_publisher<Efforts>("effort_controller/commands", qos_);
    vd_sub_ = create_subscription<Velocity>(
      "desired_velocity", qos_, [this](Velocity::ConstSharedPtr m) {on_desired(*m);});
  }

private:
  void on_desired(const Velocity & m) {
    if (static_cast<int64_t>(m.v_d.size()) != r_ || !all_finite(m.v_d) ||
      !all_finite(m.vdot_d))
    {
      ++rejected_;
      return;
    }
    vd_stamp_ = stamp_ns(m.header.stamp);
    maybe_publish();
  }

  void maybe_publish() override {
    const int64_t stamp = fresh_state_stamp();
    if (stamp < 0 || stamp != vd_stamp_) {return;}
    last_used_ = stamp;
    pub_->publish(out_);
    ++published_;
  }

  int64_t vd_stamp_ = -3;
  Efforts out_;
  rclcpp::Publisher<Efforts>::SharedPtr pub_;
  rclcpp::Subscription<Velocity>::SharedPtr vd_sub_;
};

// shell_probe stabilizer|tracker|both: "both" composes the two in one process on one
// executor, as the controllers' container does for a robot.
int main(int argc, char ** argv) {
  const std::string role = argc > 1 ? argv[1] : "";
  if (role != "stabilizer" && role != "tracker" && role != "both") {
    fprintf(stderr, "usage: shell_probe stabilizer|tracker|both --ros-args ...\n");
    return 2;
  }
  rclcpp::init(argc, argv);
  std::vector<rclcpp::Node::SharedPtr> nodes;
  if (role != "tracker") {nodes.push_back(std::make_shared<StabilizerProbe>());}
  if (role != "stabilizer") {nodes.push_back(std::make_shared<TrackerProbe>());}
  rclcpp::executors::SingleThreadedExecutor exec;
  for (auto & node : nodes) {exec.add_node(node);}
  exec.spin();
  for (auto & node : nodes) {exec.remove_node(node);}
  nodes.clear();  // the destructors write the summaries
  rclcpp::shutdown();
  return 0;
}
