#pragma once
/// ctrsense-cli: the headless tool over ctr_core. Parsing is done by free functions that throw
/// UsageError, so that each rule can be exercised on its own; run() maps every exception to a
/// one-line message on stderr and an exit code (0 ok, 1 runtime error, 2 usage error).

#include <cstddef>
#include <limits>
#include <map>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "ctr/configuration.h"
#include "ctr/cosserat.h"
#include "ctr/csv.h"
#include "ctr/snapshot.h"
#include "ctr/estimator.h"
#include "ctr/marker_metrics.h"
#include "ctr/sample_gate.h"
#include "ctr/types.h"

class QGuiApplication;

namespace ctr::session {
class Session;
}

namespace ctr::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;  ///< a file, the data or the estimate failed
inline constexpr int kExitUsage = 2;    ///< the command line itself is wrong

/// A command line that cannot be used as given (unknown option, bad number, wrong unit, ...).
/// what() is the message without the "ctrsense-cli: " prefix.
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// What a number on the command line measures; decides which unit suffixes it may carry.
enum class Quantity {
    Angle,      ///< rad (plain number), "rad", "deg"
    Length,     ///< m (plain number), "m", "mm"
    Force,      ///< N (plain number), "N"
    Moment,     ///< N·m (plain number), "Nm", "Nmm"
    Frequency,  ///< Hz (plain number), "Hz"
};

/// Parses one finite number with an optional unit suffix that fits `quantity` and returns it in
/// SI ("30deg" -> 0.5236 rad, "-12mm" -> -0.012 m). `what` names the value in messages.
/// Throws UsageError for an empty, unparsable or non-finite number or a unit that does not fit.
double parseQuantity(std::string_view text, Quantity quantity, const std::string& what);

/// Splits a comma-separated list; surrounding spaces of each item are dropped.
std::vector<std::string_view> splitList(std::string_view text);

/// Parses "--config a1,b1,...,aN,bN" (alpha_i angle, beta_i length, tube 1 = innermost first).
/// Throws UsageError unless there are exactly 2 tubeCount values, each valid for its quantity.
/// Does not check the configuration rules (that needs the robot: checkConfiguration).
Configuration parseConfiguration(std::string_view text, int tubeCount);

/// Parses "--wrench fx,fy,fz,mx,my,mz" (N, N·m). Throws UsageError unless there are exactly six
/// finite values.
Wrench parseWrench(std::string_view text);

/// Parses a whole integer in [min, max]. Throws UsageError naming `what` otherwise.
int parseInt(std::string_view text, int min, int max, const std::string& what);

/// An image size "WxH" in pixels (e.g. 1920x1080) within [minW, maxW] x [minH, maxH]: the one
/// --size parser of screenshot, plot and video. Throws UsageError naming `what`.
struct ImageSize {
    int width = 0, height = 0;
};
ImageSize parseImageSize(std::string_view text, int minW, int minH, int maxW, int maxH, const std::string& what);

/// "--filter order,cutoff_hz" of the stream command.
struct FilterSpec {
    int order = 0;
    double cutoffHz = 0;
};
/// Throws UsageError unless the text is "order,cutoff" with order in 1..8 and cutoff > 0 Hz.
FilterSpec parseFilter(std::string_view text);

/// "--full-scale F,M": the sensor's range per axis, force (N) and moment (N·m, units accepted).
/// Throws UsageError unless both are finite and > 0.
FullScale parseFullScale(std::string_view text);

/// Throws UsageError unless the text is "paper", "midpoint" or "midpoint2".
Scheme parseScheme(std::string_view text);
/// --model: "algorithm1" or "cosserat"; else UsageError naming both.
EstimatorModel parseModel(std::string_view text);

enum class OutputFrame { Base, World };
enum class WrenchFrame { Base, Sensor };

inline constexpr int kMaxThreads = 1024;
/// --sample-rate against the stream's median step: agreement within this fraction.
inline constexpr double kRateTolerance = 0.01;

/// Everything "ctrsense-cli estimate ..." was given, before any file is read.
struct EstimateArgs {
    bool help = false;
    std::string robotPath;
    // Single estimate. Kept as text: how many values --config needs depends on the robot.
    std::optional<std::string> configText;
    std::optional<std::string> wrenchText;
    // Stream.
    std::optional<std::string> wrenchCsv;
    std::optional<std::string> configCsv;
    std::optional<FilterSpec> filter;
    FullScale fullScale;  ///< --full-scale: the sensor's range; samples at or past it are saturated
    /// --threads: threads for a stream, 0 (or absent) all cores (ctr::hardwareThreads()).
    std::optional<int> threads;
    /// --sample-rate: the stream's nominal rate, Hz, for the filter; the measured rate (median
    /// step) must agree within kRateTolerance. Absent: the measured rate.
    std::optional<double> sampleRateHz;
    // Both.
    EstimatorOptions estimator;  ///< --links, --scheme, --no-gravity
    EstimatorModel model = EstimatorModel::Algorithm1;  ///< --model
    OutputFrame frame = OutputFrame::Base;
    WrenchFrame wrenchFrame = WrenchFrame::Base;
    std::optional<std::string> outPath;

    bool isStream() const { return wrenchCsv.has_value() || configCsv.has_value(); }
};

/// Parses the arguments after "estimate". Both "--opt value" and "--opt=value" work; an option
/// that takes a value always consumes the next argument, so values may start with '-'.
/// Throws UsageError for an unknown or repeated option, a missing value, a flag given a value,
/// a stray argument, a bad value or a mix of single-estimate and stream options.
EstimateArgs parseEstimateArgs(const std::vector<std::string>& args);

/// The median step of a time column (ctr/csv.h: one definition, shared with the session engine).
using ctr::medianStep;

/// Appends v in the shortest form that reads back to the same double (std::to_chars); NaN and
/// infinity never reach here (failed samples are written as empty cells).
void appendNumber(std::string& out, double v);

/// Shared by the commands (cli.cpp).
inline constexpr const char* kPoseHeader = "x,y,z,r11,r12,r13,r21,r22,r23,r31,r32,r33";
std::string formatShort(double v);
/// Appends the 3 position and 9 rotation cells (row-major) of a pose, each after a comma.
void appendPose(std::string& out, const Vec3& p, const Mat3& R);
/// Writes the whole text to the file, or to `out` when there is no path. Throws
/// std::runtime_error naming the file and the system's reason.
void writeText(const std::string& text, const std::optional<std::string>& path, std::ostream& out);
/// The shape CSV (s, pose per joint) in the chosen frame.
std::string shapeCsv(const Robot& robot, const Backbone& b, OutputFrame frame);

/// The Cosserat model's inverse solve (cli_model.cpp), its centreline resampled every 1 mm.
/// Throws std::runtime_error naming the status if it does not converge.
Backbone solveCosseratInverse(const Robot& robot, const Configuration& q, const Wrench& w_B,
                              bool gravity);
/// "ctrsense-cli simulate ..." and "ctrsense-cli accuracy-study ..." (cli_model.cpp).
int runSimulate(const std::vector<std::string>& args, std::ostream& out);
int runAccuracyStudy(const std::vector<std::string>& args, std::ostream& out);

/// "ctrsense-cli devices ...", "ctrsense-cli stream ..." and "ctrsense-cli drive ..."
/// (cli_devices.cpp): the device plugins found, a rig's devices run for a while (no estimator),
/// one move of a drive. They run a Qt event loop (the devices' signals are queued); warnings go
/// to `err`.
int runDevices(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int runStreamDevices(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int runDrive(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
/// "ctrsense-cli crop ..." (cli_session.cpp): a range of a session as a new session.
int runCrop(const std::vector<std::string>& args, std::ostream& out);
/// "ctrsense-cli import ..." and "ctrsense-cli evaluate ..." (cli_markers.cpp): tracked markers
/// into a session, and the session's estimate against them (the paper's Table 5 figures).
/// Skipped rows are reported on `err`.
int runImport(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int runEvaluate(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
/// What `evaluate` is asked: the model, scheme and links instead of session.json's (absent: the
/// session's), and the range of marker frames, s from the session's start (inclusive).
struct EvaluateRequest {
    std::optional<EstimatorModel> model;
    std::optional<Scheme> scheme;
    std::optional<int> links;
    double fromT = -std::numeric_limits<double>::infinity();
    double toT = std::numeric_limits<double>::infinity();
};
/// What `evaluate --json` prints: the paper's Table 5 figures and the counts behind them.
struct EvaluateResult {
    MarkerErrorSummary summary;
    std::size_t frames = 0;                 ///< marker frames in the range
    std::size_t framesWithoutEstimate = 0;  ///< of those, frames whose sample has no estimate
    std::map<std::string, std::size_t> noEstimate;  ///< those frames by reason (status word)
    std::size_t wrenchSamples = 0;          ///< wrench samples conditioned
    /// Per marker frame in the range: its time (s) and figures (frameError(); matched 0 and
    /// NaN figures when its sample has no estimate), as in ctr::session::SessionEvaluation.
    std::vector<double> t;
    std::vector<FrameError> perFrame;
    EstimatorModel model = EstimatorModel::Algorithm1;
    Scheme scheme = Scheme::Midpoint2;
    int links = 50;
};
/// The evaluation behind `ctrsense-cli evaluate` (cli_markers.cpp; `study table5` calls it
/// too): the session re-estimated in order and compared with its markers at each marker
/// frame. Bad marker rows are reported on `err`. Throws std::runtime_error (a file or session
/// problem, naming the file) or UsageError (settings the pipeline refuses). When
/// ctr::session::evaluateSession (ctr/reestimate.h) lands, this becomes a call to it.
EvaluateResult evaluateSessionMarkers(session::Session& s, const EvaluateRequest& request,
                                      std::ostream& err);
/// "ctrsense-cli study table5 ..." (cli_study.cpp): the paper's Table 5 on the simulated rig,
/// written as sessions and evaluated with evaluateSessionMarkers. Warnings go to `err`.
int runStudy(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
/// "ctrsense-cli register ...": the tracker frame's registration X_WT into session.json.
int runRegister(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
/// "ctrsense-cli reestimate ..." and "ctrsense-cli export-backbone ..." (cli_reestimate.cpp): a
/// session re-estimated on every core, as an estimate set or as every sample's backbone.
int runReestimate(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int runExportBackbone(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
/// "ctrsense-cli plot ..." (cli_plot.cpp, issue 12): a session's wrench plots over a range as
/// PNG or SVG, painted as the live plots are (ui/export/plot_export.h).
int runPlot(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
/// "ctrsense-cli video ..." (cli_video.cpp, issue 12): a session's replay as a video. Not yet
/// in dispatch(): its frame producers are placeholders until the scene renderer and the plot
/// painter are merged.
int runVideo(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
/// Issue 12: "ctrsense-cli report ..." (cli_report.cpp): the session's PDF report. Not in
/// dispatch yet: its 3D and wrench painters are placeholders until the real ones are merged.
int runReport(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
/// Seconds from a session's start for --from/--to/--offset: a finite number, "S" or "Ss".
/// Throws UsageError naming `what` (cli_session.cpp).
double parseSessionTime(std::string_view text, const std::string& what);
/// "ctrsense-cli record ..." (cli_devices.cpp): a rig recorded as a session while estimating.
int runRecord(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
/// "ctrsense-cli sweep ..." (cli_devices.cpp): a drive moved through a plan, each hold
/// averaged and recorded as one session plus holds.csv (docs/sweep.md).
int runSweep(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

/// "ctrsense-cli screenshot ..." (cli_export.cpp, issue 12): the 3D view of one estimate (a
/// session's at a time, or one wrench's) as a PNG, rendered offscreen with OpenGL.
int runScreenshot(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

/// Generic option parsing for the newer commands: "--opt value" and "--opt=value"; an option
/// that takes a value always consumes the next argument. Throws UsageError for an unknown or
/// repeated option, a missing value or a stray argument. Flags map to "".
struct OptionDef {
    std::string_view name;
    bool takesValue;
};
std::vector<std::pair<std::string, std::string>> parseOptions(
    const std::vector<std::string>& args, const std::vector<OptionDef>& defs,
    const std::string& command);

/// A JSON string literal of s (quotes and backslashes escaped, control characters as spaces)
/// (cli_markers.cpp).
std::string jsonString(const std::string& s);
/// A Qt GUI application for painting text into images without a display (the PNG reports):
/// the offscreen platform unless the caller chose one (cli_model.cpp).
QGuiApplication& guiForPainting();
/// A Qt GUI application that can reach OpenGL (cli_export.cpp): the platform the caller chose,
/// else xcb with a display, else offscreen, where SceneRenderer says "no OpenGL". For the
/// commands that draw the 3D scene (screenshot, video, report).
QGuiApplication& guiForOpenGL();

/// The usage texts.
std::string mainUsage();
std::string estimateUsage();

/// Runs the tool: argv[0] is the program, argv[1] the command. Writes results to `out`, one-line
/// errors ("ctrsense-cli: ...") to `err`, and returns the exit code. Never throws.
int run(int argc, const char* const* argv, std::ostream& out, std::ostream& err) noexcept;

}  // namespace ctr::cli
