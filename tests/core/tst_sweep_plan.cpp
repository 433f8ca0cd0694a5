// Issue 11 (part 2): the sweep plan (core/include/ctr/sweep_plan.h): grids expanded in
// serpentine and raster order, explicit lists, repeats walked back and forth, the shipped
// paper plan, and every error naming the file, the field and the reason.
#include <QtTest>

#include <cmath>
#include <numbers>
#include <string>

#include "ctr/sweep_plan.h"

using namespace ctr;

namespace {

const std::string kGrid2 = R"({"tubes": 2, "settle_s": 1, "average_s": 0.5, "grid": [
  {"dof": "alpha_1", "from": 0, "to": 2, "step": 1},
  {"dof": "beta_2", "from": -0.02, "to": 0, "step": 0.01}]})";

}  // namespace

class TestSweepPlan : public QObject {
    Q_OBJECT
private slots:
    void serpentineGrid();
    void rasterGridAndFixedValues();
    void explicitListAndRepeats();
    void paperPlan();
    void errors_data();
    void errors();
    void fileErrors();
};

void TestSweepPlan::serpentineGrid() {
    const SweepPlan p = parseSweepPlan(kGrid2, "p.json");
    QCOMPARE(p.tubes, 2);
    QCOMPARE(p.settleS, 1.0);
    QCOMPARE(p.averageS, 0.5);
    QCOMPARE(p.repeats, 1);
    QCOMPARE(int(p.order), int(SweepOrder::Serpentine));
    QCOMPARE(p.moveTimeoutS, 60.0);
    QCOMPARE(p.configurations.size(), std::size_t{9});
    // alpha_1 slowest; beta_2 forward, backward, forward: each step moves one DOF by one step.
    const double a1[9] = {0, 0, 0, 1, 1, 1, 2, 2, 2};
    const double b2[9] = {-0.02, -0.01, 0, 0, -0.01, -0.02, -0.02, -0.01, 0};
    for (std::size_t k = 0; k < 9; ++k) {
        const Configuration& q = p.configurations[k];
        QCOMPARE(q.tubeCount, 2);
        QCOMPARE(q.alpha[0], a1[k]);
        QCOMPARE(q.beta[1], b2[k]);
        QCOMPARE(q.beta[0], 0.0);   // not in the grid: home
        QCOMPARE(q.alpha[1], 0.0);
    }
    QCOMPARE(p.holdSeconds(), 9 * 1.5);
    QCOMPARE(p.grid.size(), std::size_t{2});
}

void TestSweepPlan::rasterGridAndFixedValues() {
    const SweepPlan p = parseSweepPlan(R"({"tubes": 2, "settle_s": 0, "average_s": 1,
        "order": "raster", "fixed": {"beta_1": -0.01, "beta_2": -0.005},
        "grid": [{"dof": "alpha_2", "from": 1, "to": -1, "step": 1},
                 {"dof": "alpha_1", "from": 0, "to": 0.5, "step": 0.25}]})");
    QCOMPARE(p.configurations.size(), std::size_t{9});
    // alpha_2 from 1 down to -1 (a range may run backwards), alpha_1 always forward.
    const double a2[9] = {1, 1, 1, 0, 0, 0, -1, -1, -1};
    const double a1[9] = {0, 0.25, 0.5, 0, 0.25, 0.5, 0, 0.25, 0.5};
    for (std::size_t k = 0; k < 9; ++k) {
        QCOMPARE(p.configurations[k].alpha[1], a2[k]);
        QCOMPARE(p.configurations[k].alpha[0], a1[k]);
        QCOMPARE(p.configurations[k].beta[0], -0.01);
        QCOMPARE(p.configurations[k].beta[1], -0.005);
    }
}

void TestSweepPlan::explicitListAndRepeats() {
    const SweepPlan p = parseSweepPlan(R"({"tubes": 1, "settle_s": 0.5, "average_s": 1, "repeats": 3,
        "move_timeout_s": 10, "configurations": [[0.1, 0], [0.2, -0.001], [0.3, 0]]})");
    QCOMPARE(p.configurations.size(), std::size_t{3});
    QCOMPARE(p.holdCount(), std::size_t{9});
    QCOMPARE(p.moveTimeoutS, 10.0);
    QCOMPARE(p.configurations[1].beta[0], -0.001);
    // Passes alternate: 0 1 2, 2 1 0, 0 1 2 (no long move back between passes).
    const std::size_t expected[9] = {0, 1, 2, 2, 1, 0, 0, 1, 2};
    for (std::size_t k = 0; k < 9; ++k) QCOMPARE(p.entryOfHold(k), expected[k]);
}

void TestSweepPlan::paperPlan() {
    const SweepPlan p = loadSweepPlanFile(CTRSENSE_SOURCE_DIR "/resources/plans/paper-sweep.json");
    QCOMPARE(p.holdCount(), std::size_t{441});
    QCOMPARE(p.settleS, 5.0);  // the paper: 5 s to relax the vibrations, then 1 s averaged
    QCOMPARE(p.averageS, 1.0);
    const double h = std::numbers::pi / 2;
    double maxStepErr = 0;
    for (std::size_t k = 0; k < p.configurations.size(); ++k) {
        const Configuration& q = p.configurations[k];
        QVERIFY(q.alpha[0] >= -h && q.alpha[0] <= h && q.alpha[1] >= -h && q.alpha[1] <= h);
        if (k == 0) continue;
        const Configuration& r = p.configurations[k - 1];
        // Serpentine: one DOF moves one 9-degree step.
        const double d = std::abs(q.alpha[0] - r.alpha[0]) + std::abs(q.alpha[1] - r.alpha[1]);
        maxStepErr = std::max(maxStepErr, std::abs(d - std::numbers::pi / 20));
    }
    QVERIFY(maxStepErr < 1e-12);
    QCOMPARE(p.configurations.front().alpha[0], -h);
    QCOMPARE(p.configurations.back().alpha[0], h);
    QCOMPARE(p.configurations.back().alpha[1], h);  // 21 rows: the last runs forward
}

void TestSweepPlan::errors_data() {
    QTest::addColumn<QString>("text");
    QTest::addColumn<QString>("expected");
    const QString base = R"("tubes": 2, "settle_s": 1, "average_s": 1)";
    QTest::newRow("syntax") << "{" << "p.json: invalid JSON at byte 2: ";
    QTest::newRow("nul") << QString("{}") + QChar(0) << "p.json: invalid JSON at byte 3: a NUL byte";
    QTest::newRow("duplicate") << "{\"tubes\": 2, \"tubes\": 2}" << "p.json: tubes: duplicate field";
    QTest::newRow("unknown") << "{" + base + R"(, "speed": 1, "configurations": [[0,0,0,0]]})"
                             << "p.json: speed: unknown field (allowed: ";
    QTest::newRow("no tubes") << R"({"settle_s": 1, "average_s": 1, "configurations": []})"
                              << "p.json: tubes: missing required field";
    QTest::newRow("tubes 9") << R"({"tubes": 9, "settle_s": 1, "average_s": 1, "configurations": []})"
                             << "p.json: tubes: must be 1..8, got 9";
    QTest::newRow("tubes 1.5") << R"({"tubes": 1.5, "settle_s": 1, "average_s": 1, "configurations": []})"
                               << "p.json: tubes: integer expected, got a number with a fraction";
    QTest::newRow("average 0") << R"({"tubes": 2, "settle_s": 1, "average_s": 0, "configurations": []})"
                               << "p.json: average_s: must be > 0 and <= 3600 s, got 0";
    QTest::newRow("settle string") << R"({"tubes": 2, "settle_s": "1", "average_s": 1, "configurations": []})"
                                   << "p.json: settle_s: number expected, got string";
    QTest::newRow("neither") << "{" + base + "}"
                             << "p.json: give either \"grid\" or \"configurations\" (exactly one)";
    QTest::newRow("both") << "{" + base + R"(, "grid": [], "configurations": []})"
                          << "p.json: give either \"grid\" or \"configurations\"";
    QTest::newRow("empty list") << "{" + base + R"(, "configurations": []})"
                                << "p.json: configurations: no configuration";
    QTest::newRow("row width") << "{" + base + R"(, "configurations": [[0,0,0,0], [0,0,0]]})"
                               << "p.json: configurations[1]: array of 4 numbers expected (alpha_1, "
                                  "beta_1, ..., alpha_2, beta_2), got array of 3";
    QTest::newRow("beta > 0") << "{" + base + R"(, "configurations": [[0,0,0,0.001]]})"
                              << "p.json: configurations[0][3]: must be >= -5 and <= 0 m (beta <= 0";
    QTest::newRow("alpha huge") << "{" + base + R"(, "configurations": [[2000,0,0,0]]})"
                                << "p.json: configurations[0][0]: must be >= -1000 and <= 1000 rad, got 2000";
    QTest::newRow("order for a list") << "{" + base + R"(, "order": "raster", "configurations": [[0,0,0,0]]})"
                                      << "p.json: order: applies to a grid only";
    QTest::newRow("order word") << "{" + base + R"(, "order": "zigzag", "grid": []})"
                                << "p.json: order: must be \"serpentine\" or \"raster\", got 'zigzag'";
    QTest::newRow("repeats 0") << "{" + base + R"(, "repeats": 0, "configurations": [[0,0,0,0]]})"
                               << "p.json: repeats: must be 1..1000, got 0";
    QTest::newRow("empty grid") << "{" + base + R"(, "grid": []})" << "p.json: grid: no DOF";
    QTest::newRow("grid dof") << "{" + base + R"(, "grid": [{"dof": "alpha_3", "from": 0, "to": 1, "step": 1}]})"
                              << "p.json: grid[0].dof: 'alpha_3' is not a DOF of a 2-tube robot";
    QTest::newRow("grid twice") << "{" + base + R"(, "grid": [{"dof": "alpha_1", "from": 0, "to": 1, "step": 1},
                                                         {"dof": "alpha_1", "from": 0, "to": 1, "step": 1}]})"
                                << "p.json: grid[1].dof: alpha_1 is given twice";
    QTest::newRow("grid step 0") << "{" + base + R"(, "grid": [{"dof": "alpha_1", "from": 0, "to": 1, "step": 0}]})"
                                 << "p.json: grid[0].step: must be > 0";
    QTest::newRow("grid step") << "{" + base + R"(, "grid": [{"dof": "alpha_1", "from": 0, "to": 1, "step": 0.3}]})"
                               << "p.json: grid[0].step: the range 0..1 is not a whole number of steps of 0.3";
    QTest::newRow("grid missing to") << "{" + base + R"(, "grid": [{"dof": "alpha_1", "from": 0, "step": 1}]})"
                                     << "p.json: grid[0].to: missing required field";
    QTest::newRow("grid too big") << "{" + base + R"(, "grid": [{"dof": "alpha_1", "from": 0, "to": 400, "step": 1},
                                                           {"dof": "alpha_2", "from": 0, "to": 400, "step": 1}]})"
                                  << "p.json: grid: more than 100000 holds";
    QTest::newRow("fixed and grid") << "{" + base + R"(, "fixed": {"alpha_1": 0}, "grid": [{"dof": "alpha_1", "from": 0, "to": 1, "step": 1}]})"
                                    << "p.json: grid[0].dof: alpha_1 is also in \"fixed\"";
    QTest::newRow("fixed dof") << "{" + base + R"(, "fixed": {"gamma_1": 0}, "grid": [{"dof": "alpha_1", "from": 0, "to": 1, "step": 1}]})"
                               << "p.json: fixed.gamma_1: not a DOF of a 2-tube robot";
    QTest::newRow("deep") << QString(40, '[') << "p.json: [0][0][0][0][0][0][0][0][0][0][0][0][0][0][0]: nested deeper than 16 levels";
}

void TestSweepPlan::errors() {
    QFETCH(QString, text);
    QFETCH(QString, expected);
    try {
        parseSweepPlan(text.toStdString(), "p.json");
        QFAIL("accepted");
    } catch (const SweepPlanError& e) {
        QVERIFY2(QString::fromStdString(e.what()).startsWith(expected), e.what());
        QCOMPARE(QString::fromStdString(e.file()), QString("p.json"));
    }
}

void TestSweepPlan::fileErrors() {
    try {
        loadSweepPlanFile("/nonexistent/plan.json");
        QFAIL("accepted");
    } catch (const SweepPlanError& e) {
        QVERIFY2(QString::fromStdString(e.what()).startsWith("/nonexistent/plan.json: "), e.what());
    }
    try {
        loadSweepPlanFile("/");
        QFAIL("accepted");
    } catch (const SweepPlanError& e) {
        QVERIFY2(QString::fromStdString(e.what()).contains("directory"), e.what());
    }
}

QTEST_GUILESS_MAIN(TestSweepPlan)
#include "tst_sweep_plan.moc"
