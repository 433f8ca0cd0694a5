// EstimatorSettingsWidget: settings round trip, one signal per user change, tare, limits.

#include <QCheckBox>
#include <QComboBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QGroupBox>
#include <QPushButton>
#include <QSignalSpy>
#include <QSpinBox>
#include <QTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)
#include <functional>

#include "widgets/estimator_settings.h"

using ctr::EstimatorModel;
using ctr::Scheme;
using ctr::ui::EstimatorSettings;
using ctr::ui::EstimatorSettingsWidget;

namespace {

EstimatorSettings make(Scheme scheme, int links, bool gravity, EstimatorModel model, bool filterOn,
                       int order, double cutoffHz) {
    EstimatorSettings s;
    s.estimator.scheme = scheme;
    s.estimator.linksPerSegment = links;
    s.estimator.gravity = gravity;
    s.model = model;
    s.filterOn = filterOn;
    s.filterOrder = order;
    s.filterCutoffHz = cutoffHz;
    return s;
}

using Edit = std::function<void(EstimatorSettingsWidget&)>;

}  // namespace

Q_DECLARE_METATYPE(Edit)

class TestEstimatorSettings : public QObject {
    Q_OBJECT

private slots:
    void defaults();
    void roundTrip_data();
    void roundTrip();
    void userChangeEmitsOnce_data();
    void userChangeEmitsOnce();
    void tare();
    void limits();
    void renders();
};

void TestEstimatorSettings::defaults() {
    EstimatorSettingsWidget w;
    const EstimatorSettings s = w.settings();
    QVERIFY(s == EstimatorSettings{});
    QCOMPARE(s.estimator.linksPerSegment, 50);
    QCOMPARE(s.filterOrder, 5);  // the paper's filter
    // Issue 8: midpoint2 is the default scheme (second order in any plane); paper stays
    // selectable.
    QCOMPARE(s.estimator.scheme, Scheme::Midpoint2);
    auto* scheme = w.findChild<QComboBox*>("schemeCombo");
    QCOMPARE(scheme->count(), 3);
    // The names are ctr::toString's, so they read like the CLI's --scheme values.
    QCOMPARE(scheme->itemText(0), QString::fromLatin1(ctr::toString(Scheme::Paper)));
    QCOMPARE(scheme->itemText(1), QStringLiteral("midpoint"));
    QCOMPARE(scheme->itemText(2), QStringLiteral("midpoint2"));
    QCOMPARE(scheme->currentIndex(), 2);
    scheme->setCurrentIndex(0);
    QCOMPARE(w.settings().estimator.scheme, Scheme::Paper);
    QVERIFY(w.findChild<QDoubleSpinBox*>("cutoffSpin")->suffix().contains(QStringLiteral("Hz")));
}

void TestEstimatorSettings::roundTrip_data() {
    QTest::addColumn<EstimatorSettings>("settings");
    QTest::newRow("paper, 1 link, Cosserat, filter off")
        << make(Scheme::Paper, 1, false, EstimatorModel::Cosserat, false, 1, 0.5);
    QTest::newRow("midpoint2, 1000 links, both, 8th order 250 Hz")
        << make(Scheme::Midpoint2, 1000, true, EstimatorModel::Both, true, 8, 250.0);
    QTest::newRow("midpoint, 73 links, Algorithm 1, 3rd order 12.5 Hz")
        << make(Scheme::Midpoint, 73, true, EstimatorModel::Algorithm1, true, 3, 12.5);
}

void TestEstimatorSettings::roundTrip() {
    QFETCH(EstimatorSettings, settings);
    EstimatorSettingsWidget w;
    QSignalSpy spy(&w, &EstimatorSettingsWidget::settingsChanged);
    w.setSettings(settings);
    QCOMPARE(spy.count(), 0);  // programmatic: no echo
    const EstimatorSettings got = w.settings();
    QVERIFY(got == settings);
    // The cutoff has one decimal in the spin box; these values are exact in it.
    QCOMPARE(got.filterCutoffHz, settings.filterCutoffHz);
}

void TestEstimatorSettings::userChangeEmitsOnce_data() {
    QTest::addColumn<Edit>("edit");
    QTest::addColumn<EstimatorSettings>("expected");
    const EstimatorSettings d;
    EstimatorSettings e = d;
    e.estimator.scheme = Scheme::Paper;
    QTest::newRow("scheme") << Edit([](EstimatorSettingsWidget& w) {
        w.findChild<QComboBox*>("schemeCombo")->setCurrentIndex(0);
    }) << e;
    e = d;
    e.estimator.linksPerSegment = 200;
    QTest::newRow("links") << Edit([](EstimatorSettingsWidget& w) {
        w.findChild<QSpinBox*>("linksSpin")->setValue(200);
    }) << e;
    e = d;
    e.estimator.gravity = false;
    QTest::newRow("gravity") << Edit([](EstimatorSettingsWidget& w) {
        w.findChild<QCheckBox*>("gravityCheck")->click();
    }) << e;
    e = d;
    e.model = EstimatorModel::Both;
    QTest::newRow("model") << Edit([](EstimatorSettingsWidget& w) {
        w.findChild<QComboBox*>("modelCombo")->setCurrentIndex(2);
    }) << e;
    e = d;
    e.filterOn = false;
    QTest::newRow("filter off") << Edit([](EstimatorSettingsWidget& w) {
        w.findChild<QGroupBox*>("filterGroup")->setChecked(false);
    }) << e;
    e = d;
    e.filterOrder = 2;
    QTest::newRow("order") << Edit([](EstimatorSettingsWidget& w) {
        w.findChild<QSpinBox*>("orderSpin")->setValue(2);
    }) << e;
    e = d;
    e.filterCutoffHz = 45.5;
    QTest::newRow("cutoff") << Edit([](EstimatorSettingsWidget& w) {
        w.findChild<QDoubleSpinBox*>("cutoffSpin")->setValue(45.5);
    }) << e;
}

void TestEstimatorSettings::userChangeEmitsOnce() {
    QFETCH(Edit, edit);
    QFETCH(EstimatorSettings, expected);
    EstimatorSettingsWidget w;
    QSignalSpy spy(&w, &EstimatorSettingsWidget::settingsChanged);
    edit(w);
    QCOMPARE(spy.count(), 1);
    QVERIFY(spy.at(0).at(0).value<EstimatorSettings>() == expected);
    QVERIFY(w.settings() == expected);
}

void TestEstimatorSettings::tare() {
    EstimatorSettingsWidget w;
    QSignalSpy tare(&w, &EstimatorSettingsWidget::tareRequested);
    QSignalSpy changed(&w, &EstimatorSettingsWidget::settingsChanged);
    w.findChild<QPushButton*>("tareButton")->click();
    QCOMPARE(tare.count(), 1);
    QCOMPARE(changed.count(), 0);
}

void TestEstimatorSettings::limits() {
    EstimatorSettingsWidget w;
    // Out-of-range values are clamped to the controls' ranges (1..1000 links, order 1..8).
    w.setSettings(make(Scheme::Midpoint, 5000, true, EstimatorModel::Algorithm1, true, 12, 30));
    QCOMPARE(w.settings().estimator.linksPerSegment, EstimatorSettingsWidget::kMaxLinks);
    QCOMPARE(w.settings().filterOrder, EstimatorSettingsWidget::kMaxOrder);
    w.setSettings(make(Scheme::Midpoint, 0, true, EstimatorModel::Algorithm1, true, 0, 30));
    QCOMPARE(w.settings().estimator.linksPerSegment, EstimatorSettingsWidget::kMinLinks);
    QCOMPARE(w.settings().filterOrder, EstimatorSettingsWidget::kMinOrder);

    // At 100 Hz the cutoff must stay below 50 Hz: the spin box caps at 49.9 Hz (one 0.1 Hz
    // step below Nyquist) and the clamped value is announced.
    w.setSettings(make(Scheme::Midpoint, 50, true, EstimatorModel::Algorithm1, true, 5, 60));
    QSignalSpy spy(&w, &EstimatorSettingsWidget::settingsChanged);
    w.setSampleRateHz(100);
    QCOMPARE(w.settings().filterCutoffHz, 49.9);
    QCOMPARE(spy.count(), 1);
    w.setSampleRateHz(8000);  // a higher cap leaves the value alone
    QCOMPARE(w.settings().filterCutoffHz, 49.9);
    QCOMPARE(spy.count(), 1);
    w.findChild<QDoubleSpinBox*>("cutoffSpin")->setValue(5000);
    QCOMPARE(w.settings().filterCutoffHz, 3999.9);
}

void TestEstimatorSettings::renders() {
    EstimatorSettingsWidget w;
    w.resize(w.sizeHint().expandedTo(QSize(360, 0)));
    const QImage image = w.grab().toImage();
    QVERIFY(!image.isNull());
    const QString dir = QStringLiteral(CTRSENSE_BINARY_DIR "/test-output");
    QDir().mkpath(dir);
    QVERIFY(image.save(dir + "/estimator_settings.png"));
}

QTEST_MAIN(TestEstimatorSettings)
#include "tst_estimator_settings.moc"
