// A controller shaped like a ros2_control controller, without ROS: the class
// in ros2_like_controller.hpp (joints mapped by name, the wheel-order check,
// the reference from dualctl's trajectory sampler) driving a loaded Neurobot
// along a 1 m circle; main() plays the controller manager and the hardware,
// and at the end saves the learned estimate and restores it into a new
// controller.
//
// Build (after `cargo build --release -p dualctl-ffi`):
//   g++ -std=c++17 -Wall -Wextra -Werror -Iinclude examples/c/ros2_like_controller.cpp
//       target/release/libdualctl_ffi.a -lm -lpthread -ldl -o ros2_like_controller
// (one line), or with CMake / pkg-config (crates/ffi/README.md).
#include <cmath>
#include <cstdio>
#include <vector>

#include "ros2_like_controller.hpp"

int main() {
    using namespace demo;
    if (dualctl::abi_version() != DUALCTL_ABI_VERSION) {
        std::fprintf(stderr, "libdualctl_ffi has C ABI %u, this program was built for %d\n",
                     dualctl::abi_version(), DUALCTL_ABI_VERSION);
        return 1;
    }
    Robot robot;
    Hardware hw = robot.interfaces();  // left, then right, as a diff-drive URDF
    Parameters params;                 // the joints by name
    DualAdaptiveController controller;
    if (controller.on_configure(params, hw) != CallbackReturn::SUCCESS) return 1;
    if (controller.on_activate() != CallbackReturn::SUCCESS) return 1;

    // A bad parameter is refused in on_configure, with the library's message,
    // and so is a joint the hardware does not have.
    DualAdaptiveController bad;
    Parameters bad_period;
    bad_period.period = -1.0;
    if (bad.on_configure(bad_period, hw) != CallbackReturn::ERROR) return 1;
    Parameters bad_joint;
    bad_joint.left_wheel_name = "front_left_wheel_joint";
    if (bad.on_configure(bad_joint, hw) != CallbackReturn::ERROR) return 1;

    double error = 0.0;
    const double period = params.period;
    const int steps = static_cast<int>(40.0 / period);
    for (int k = 0; k <= steps; ++k) {
        const double t = k * period;
        if (controller.update(Time{t}, Duration{period}) != ReturnType::OK) return 1;
        const auto &ref = controller.last_reference().now;
        error = std::hypot(ref.pose[0] - robot.pose[0], ref.pose[1] - robot.pose[1]);
        if (k % 100 == 0)
            std::printf("t = %5.1f s  error = %.4f m  effort (right, left) = (%+.3f, %+.3f) N m  update %d\n",
                        t, error, robot.effort[DUALCTL_WHEEL_RIGHT], robot.effort[DUALCTL_WHEEL_LEFT],
                        static_cast<int>(controller.last_output().update()));
        for (int i = 0; i < 10; ++i) robot.advance(period / 10);
    }
    std::printf("dualctl %s (C ABI %u): final tracking error %.4f m\n", dualctl::version().c_str(),
                dualctl::abi_version(), error);

    // Shutdown: the learned estimate saved, then restored into a new
    // controller (the next start), where it reads back the same.
    std::vector<double> z, p, z2, p2;
    bool restored = false;
    try {
        controller.save_estimate(z, p);
        dualctl::Config cfg(DUALCTL_KIND_UT_DUA);
        cfg.raw.period = params.period;
        cfg.raw.safety = DUALCTL_SAFETY_ROBUST;
        cfg.raw.torque_limit = 6.0;
        dualctl::Controller next(cfg);
        restored = next.reset_estimate(z, p) == DUALCTL_OK;
        next.estimate(z2, p2);
        restored = restored && z2 == z && p2 == p;
        // NTNA has no estimate: an Error with DUALCTL_ERR_NOT_ADAPTIVE.
        dualctl::Controller ntna{dualctl::Config(DUALCTL_KIND_NTNA)};
        try {
            ntna.estimate(z2, p2);
            restored = false;
        } catch (const dualctl::Error &e) {
            restored = restored && e.status() == DUALCTL_ERR_NOT_ADAPTIVE;
        }
    } catch (const dualctl::Error &e) {
        std::fprintf(stderr, "estimate: %s\n", e.what());
    }
    std::printf("estimate saved and restored: %zu weights%s\n", z.size(), restored ? "" : " FAILED");
    return error < 0.05 && !controller.wheel_order_fault() && restored ? 0 : 1;
}
