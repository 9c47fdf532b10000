// The wheel order, end to end (scripts/ffi.sh, also under AddressSanitizer +
// UBSan): the ros2-shaped controller of examples/c/ros2_like_controller.hpp
// on the loaded Neurobot, whose hardware lists its joints left then right as
// a diff-drive URDF does.
//  1. The joints mapped by name: the circle (counter-clockwise) is tracked
//     to within 5 cm, the robot turns left as the reference does (positive
//     mean heading rate), dualctl's commands put more speed on the right
//     wheel (nu_command[DUALCTL_WHEEL_RIGHT] > [DUALCTL_WHEEL_LEFT]), and no
//     wheel-order fault.
//  2. The two joint names swapped (a misconfigured left/right): the robot
//     turns the wrong way (clockwise) while the reference turns left, and
//     the controller detects it within 5 s: a wheel-order fault, zero effort
//     from then on, update() returning ERROR.
// Closes with "N passed, M failed"; exit status 0 when none failed.
#include <cmath>
#include <cstdio>

#include "ros2_like_controller.hpp"

static int passed, failed;

#define CHECK(cond)                                                            \
    do {                                                                       \
        if (cond) {                                                            \
            ++passed;                                                          \
        } else {                                                               \
            ++failed;                                                          \
            std::fprintf(stderr, "%s:%d: FAILED: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                      \
    } while (0)

struct Run {
    double final_error = 0.0;
    double max_error = 0.0;
    double heading_rate = 0.0;      // mean dphi/dt of the robot over the first 5 s (rad/s)
    double ref_heading_rate = 0.0;  // the reference's omega (rad/s)
    double nu_command_diff = 0.0;   // mean nu_c[right] - nu_c[left] over the OK steps
    double fault_at = -1.0;         // when the wheel-order fault latched (s), -1: never
    bool zero_after_fault = true;   // zero effort on every step after it
    int errors = 0;                 // update() returned ERROR
    bool sampler_off = false;       // the library's circle differs from the formula
};

static Run drive(bool swapped) {
    using namespace demo;
    Robot robot;
    Hardware hw = robot.interfaces();
    Parameters params;
    if (swapped) std::swap(params.left_wheel_name, params.right_wheel_name);
    DualAdaptiveController controller;
    Run run;
    if (controller.on_configure(params, hw) != CallbackReturn::SUCCESS ||
        controller.on_activate() != CallbackReturn::SUCCESS) {
        run.errors = -1;
        return run;
    }
    const double period = params.period;
    double unwrapped = 0.0, previous = robot.pose[2];
    int ok_steps = 0;
    for (int k = 0; k <= static_cast<int>(40.0 / period); ++k) {
        const double t = k * period;
        const bool ok = controller.update(Time{t}, Duration{period}) == ReturnType::OK;
        if (!ok) ++run.errors;
        if (controller.wheel_order_fault() && run.fault_at < 0) run.fault_at = t;
        if (run.fault_at >= 0 && (robot.effort[0] != 0.0 || robot.effort[1] != 0.0))
            run.zero_after_fault = false;
        if (ok) {
            const auto &o = controller.last_output();
            run.nu_command_diff += o.nu_command[DUALCTL_WHEEL_RIGHT] - o.nu_command[DUALCTL_WHEEL_LEFT];
            ++ok_steps;
        }
        // The reference itself (the controller stops sampling it after a
        // fault): the 1 m circle at 0.3 m/s, counter-clockwise from the origin.
        const double a = 0.3 * t;
        const dualctl::RefSample ref{{std::sin(a), 1.0 - std::cos(a), 0.0}, 0.3, 0.3};
        if (ok) {
            const auto &lib = controller.last_reference().now;
            if (std::hypot(lib.pose[0] - ref.pose[0], lib.pose[1] - ref.pose[1]) > 1e-12 ||
                lib.omega != ref.omega)
                run.sampler_off = true;
        }
        if (t <= 5.0) run.ref_heading_rate = ref.omega;
        run.final_error = std::hypot(ref.pose[0] - robot.pose[0], ref.pose[1] - robot.pose[1]);
        run.max_error = std::fmax(run.max_error, run.final_error);
        for (int i = 0; i < 10; ++i) robot.advance(period / 10);
        const double d = robot.pose[2] - previous;
        unwrapped += std::atan2(std::sin(d), std::cos(d));
        previous = robot.pose[2];
        if (std::fabs(t + period - 5.0) < 1e-9) run.heading_rate = unwrapped / 5.0;
    }
    if (ok_steps > 0) run.nu_command_diff /= ok_steps;
    std::printf("%s: final error %.3f m, heading rate over 5 s %+.3f rad/s (reference %+.3f), "
                "nu_c right - left %+.3f rad/s, wheel-order fault at %.2f s, %d ERROR steps, "
                "max error %.3f m\n",
                swapped ? "swapped joints" : "joints by name", run.final_error, run.heading_rate,
                run.ref_heading_rate, run.nu_command_diff, run.fault_at, run.errors, run.max_error);
    return run;
}

int main() {
    const Run good = drive(false);
    CHECK(good.errors == 0);
    CHECK(good.final_error < 0.05 && good.max_error < 0.15);
    CHECK(good.ref_heading_rate > 0.0);
    CHECK(good.heading_rate > 0.5 * good.ref_heading_rate);  // turns left, as the reference
    CHECK(good.nu_command_diff > 0.0);                      // turning left: the right wheel faster
    CHECK(good.fault_at < 0);
    CHECK(!good.sampler_off);

    const Run bad = drive(true);
    CHECK(bad.heading_rate < 0.0);                // turns right while the reference turns left
    CHECK(bad.fault_at >= 0 && bad.fault_at <= 5.0);  // detected
    CHECK(bad.zero_after_fault);
    CHECK(bad.errors > 0);
    CHECK(bad.max_error > 1.0);  // stopped, the reference gone on without it
    std::printf("wheel_order: %d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
