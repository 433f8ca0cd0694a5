// The Devices dock's settings form (app/gui/device_settings_form.h; issue 9: "a settings form
// the plugin describes ... the same description drives URI parsing and validation"), on the
// offscreen platform (label ui): one editor per spec of a test schema with its range, unit and
// default; the form's URI is the one devices::deviceUri writes and settingsFromUri reads back
// exactly; values the schema refuses are refused with the schema's own message naming the
// field; mm and degrees at the form's edge only, SI inside, bit for bit when not edited.
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSignalSpy>
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <cmath>
#include <numbers>

#include "ctr/devices/device_factory.h"
#include "ctr/devices/device_uri.h"
#include "ctr/devices/settings_schema.h"
#include "device_settings_form.h"

using namespace ctr;
using namespace ctr::devices;
using ctr::gui::DeviceSettingsForm;

namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

/// A schema with every type, a required host, a port, SI lengths and angles and a checked string.
SettingsSchema testSchema() {
    using S = SettingSpec;
    return SettingsSchema(
        QStringLiteral("testdev"),
        {
            S::text(QStringLiteral("host"), {}, QStringLiteral("network address"))
                .inUri(UriPart::Host)
                .mandatory(),
            S::integer(QStringLiteral("port"), {}, 1, 65535, 49152, QStringLiteral("UDP port"))
                .inUri(UriPart::Port),
            S::real(QStringLiteral("rate_hz"), QStringLiteral("Hz"), 1, 8000, 1000,
                    QStringLiteral("samples per second")),
            S::boolean(QStringLiteral("left_handed"), false, QStringLiteral("axes")),
            S::choice(QStringLiteral("filter"), {"none", "fast", "slow"}, QStringLiteral("none"),
                      QStringLiteral("hardware filter")),
            S::real(QStringLiteral("offset_m"), QStringLiteral("m"), -0.1, 0.1, 0.0125,
                    QStringLiteral("a length")),
            S::real(QStringLiteral("angle_rad"), QStringLiteral("rad"), -kTwoPi, kTwoPi, 0.5,
                    QStringLiteral("an angle")),
            S::integer(QStringLiteral("seed"), {}, 0, kMaxExactInteger, 7, QStringLiteral("seed")),
            S::text(QStringLiteral("map"), QStringLiteral("X:alpha_1"), QStringLiteral("axes"))
                .checkedBy([](const QString& v) {
                    return v.contains(QLatin1Char(':')) ? std::string()
                                                        : std::string("needs AXIS:DOF");
                }),
        });
}

template <class W>
W* editorOf(const DeviceSettingsForm& form, const char* name) {
    return qobject_cast<W*>(form.editor(QString::fromLatin1(name)));
}

/// The settings `uri` gives for the test schema (the URI parser: split, schema, validate).
QJsonObject parsed(const QString& uri) {
    return settingsFromUri(splitDeviceUri(uri), testSchema(), uri);
}

}  // namespace

class TestDeviceSettingsForm : public QObject {
    Q_OBJECT
private slots:
    void displayUnits();
    void oneEditorPerSpecWithRangesAndDefaults();
    void notEditedGivesBackTheSettingsBitForBit();
    void editedAndAppliedGivesTheUriTheParserReadsBack();
    void outOfRangeIsRefusedNamingTheField();
    void schemaRefusalsAreShownNamingTheField();
    void clearedFormHasNoEditors();
};

void TestDeviceSettingsForm::displayUnits() {
    QCOMPARE(gui::displayUnitFor("m").label, QString("mm"));
    QCOMPARE(gui::displayUnitFor("m").scale, 1e3);
    QCOMPARE(gui::displayUnitFor("m/s").label, QString("mm/s"));
    QCOMPARE(gui::displayUnitFor("rad").label, QString("°"));
    QCOMPARE(gui::displayUnitFor("rad").scale, 180.0 / std::numbers::pi);
    QCOMPARE(gui::displayUnitFor("rad/s").label, QString("°/s"));
    QCOMPARE(gui::displayUnitFor("Hz").label, QString("Hz"));
    QCOMPARE(gui::displayUnitFor("Hz").scale, 1.0);
    QCOMPARE(gui::displayUnitFor("N·m").scale, 1.0);
    QCOMPARE(gui::displayUnitFor("").label, QString());
}

void TestDeviceSettingsForm::oneEditorPerSpecWithRangesAndDefaults() {
    const SettingsSchema schema = testSchema();
    DeviceSettingsForm form;
    form.setDevice("sensor (test)", schema, "testdev", schema.defaults());
    QVERIFY(form.hasDevice());
    // One editor per spec, named after it, and nothing else named like one.
    int editors = 0;
    for (QWidget* w : form.findChildren<QWidget*>())
        if (w->objectName().startsWith("devices.setting.")) ++editors;
    QCOMPARE(editors, static_cast<int>(schema.specs().size()));
    for (const SettingSpec& s : schema.specs()) QVERIFY2(form.editor(s.name), qPrintable(s.name));

    auto* host = editorOf<QLineEdit>(form, "host");
    QVERIFY(host);
    QCOMPARE(host->text(), QString());  // required: no default
    auto* port = editorOf<QDoubleSpinBox>(form, "port");
    QVERIFY(port);
    QCOMPARE(port->decimals(), 0);
    QCOMPARE(port->minimum(), 1.0);
    QCOMPARE(port->maximum(), 65535.0);
    QCOMPARE(port->value(), 49152.0);
    auto* rate = editorOf<QDoubleSpinBox>(form, "rate_hz");
    QVERIFY(rate);
    QCOMPARE(rate->minimum(), 1.0);
    QCOMPARE(rate->maximum(), 8000.0);
    QCOMPARE(rate->value(), 1000.0);
    QCOMPARE(rate->suffix(), QString(" Hz"));
    QCOMPARE(rate->text(), QString("1000 Hz"));  // no trailing zeros
    auto* left = editorOf<QCheckBox>(form, "left_handed");
    QVERIFY(left);
    QVERIFY(!left->isChecked());
    auto* filter = editorOf<QComboBox>(form, "filter");
    QVERIFY(filter);
    QCOMPARE(filter->count(), 3);
    QCOMPARE(filter->itemText(2), QString("slow"));
    QCOMPARE(filter->currentText(), QString("none"));
    // Lengths in mm, angles in degrees, at the form's edge.
    auto* offset = editorOf<QDoubleSpinBox>(form, "offset_m");
    QVERIFY(offset);
    QCOMPARE(offset->suffix(), QString(" mm"));
    QCOMPARE(offset->minimum(), -100.0);
    QCOMPARE(offset->maximum(), 100.0);
    QCOMPARE(offset->value(), 12.5);
    QCOMPARE(offset->text(), QString("12.5 mm"));
    auto* angle = editorOf<QDoubleSpinBox>(form, "angle_rad");
    QVERIFY(angle);
    QCOMPARE(angle->suffix(), QString(" °"));
    QVERIFY(std::abs(angle->maximum() - 360.0) < 1e-9);
    QVERIFY(std::abs(angle->minimum() + 360.0) < 1e-9);
    QVERIFY(std::abs(angle->value() - 0.5 * 180 / std::numbers::pi) < 1e-9);  // 28.647889757°
    auto* seed = editorOf<QDoubleSpinBox>(form, "seed");
    QVERIFY(seed);
    QCOMPARE(seed->maximum(), kMaxExactInteger);
    QCOMPARE(seed->value(), 7.0);
    auto* map = editorOf<QLineEdit>(form, "map");
    QVERIFY(map);
    QCOMPARE(map->text(), QString("X:alpha_1"));
    // The tool tip gives the description and the range in the shown unit and the URI's.
    QVERIFY(offset->toolTip().contains("a length"));
    QVERIFY2(offset->toolTip().contains("-100..100 mm"), qPrintable(offset->toolTip()));
    QVERIFY(offset->toolTip().contains("offset_m"));
}

void TestDeviceSettingsForm::notEditedGivesBackTheSettingsBitForBit() {
    // Values with more digits than the spin box shows (9 decimals of mm or degrees) come back
    // exactly, not as their rounded, converted display.
    const QString uri =
        "testdev://10.0.0.2:5000?rate_hz=1234.56789012345&offset_m=0.0333333333333333"
        "&angle_rad=1.2345678901234567&seed=9007199254740991";
    const QJsonObject settings = parsed(uri);
    DeviceSettingsForm form;
    form.setDevice("t", testSchema(), "testdev", settings);
    QCOMPARE(form.settings(), settings);
    QCOMPARE(form.settings().value("offset_m").toDouble(), 0.0333333333333333);
    QCOMPARE(form.settings().value("seed").toDouble(), 9007199254740991.0);
    QString error;
    QCOMPARE(form.uri(&error), deviceUri(testSchema(), "testdev", settings));
    QVERIFY2(error.isEmpty(), qPrintable(error));
    // The display shows the converted value, trimmed.
    QCOMPARE(editorOf<QDoubleSpinBox>(form, "offset_m")->text(), QString("33.333333333 mm"));
}

void TestDeviceSettingsForm::editedAndAppliedGivesTheUriTheParserReadsBack() {
    DeviceSettingsForm form;
    form.show();
    form.setDevice("t", testSchema(), "testdev", parsed("testdev://10.0.0.2:5000"));
    QSignalSpy applied(&form, &DeviceSettingsForm::applyRequested);
    // Typed like an operator: the rate.
    auto* rate = editorOf<QDoubleSpinBox>(form, "rate_hz");
    rate->setFocus();
    rate->selectAll();
    QTest::keyClicks(rate, "4000");
    QCOMPARE(rate->value(), 4000.0);
    editorOf<QCheckBox>(form, "left_handed")->setChecked(true);
    editorOf<QComboBox>(form, "filter")->setCurrentIndex(1);
    editorOf<QDoubleSpinBox>(form, "offset_m")->setValue(25.0);    // mm
    editorOf<QDoubleSpinBox>(form, "angle_rad")->setValue(-90.0);  // degrees
    editorOf<QDoubleSpinBox>(form, "port")->setValue(6000);
    editorOf<QLineEdit>(form, "map")->setText("Y:beta_2");
    editorOf<QLineEdit>(form, "host")->setText("192.168.1.1");
    // SI inside.
    const QJsonObject s = form.settings();
    QCOMPARE(s.value("rate_hz").toDouble(), 4000.0);
    QCOMPARE(s.value("offset_m").toDouble(), 25.0 / 1e3);
    QCOMPARE(s.value("angle_rad").toDouble(), -90.0 / (180.0 / std::numbers::pi));
    QVERIFY(std::abs(s.value("angle_rad").toDouble() + std::numbers::pi / 2) < 1e-15);
    QCOMPARE(s.value("left_handed").toBool(), true);
    QCOMPARE(s.value("port").toDouble(), 6000.0);

    auto* apply = form.findChild<QPushButton*>("devices.settings.apply");
    QVERIFY(apply && apply->isEnabled());
    apply->click();
    QCOMPARE(applied.count(), 1);
    const QString uri = applied.at(0).at(0).toString();
    // The canonical URI: host, port, then the query keys that differ from their defaults, in the
    // schema's order.
    const QString angle = SettingsSchema::valueToText(*testSchema().find("angle_rad"),
                                                      -90.0 / (180.0 / std::numbers::pi));
    QCOMPARE(uri,
             "testdev://192.168.1.1:6000?rate_hz=4000&left_handed=1&filter=fast"
             "&offset_m=0.025&angle_rad=" +
                 angle + "&map=Y:beta_2");
    QCOMPARE(angle, QString("-1.5707963267948966"));
    // The URI parser reads it back to exactly the form's settings, complete.
    QCOMPARE(parsed(uri), testSchema().validate(s));
    QCOMPARE(deviceUri(testSchema(), "testdev", parsed(uri)), uri);
    QVERIFY(form.errorText().isEmpty());
}

void TestDeviceSettingsForm::outOfRangeIsRefusedNamingTheField() {
    DeviceSettingsForm form;
    form.show();
    form.setDevice("t", testSchema(), "testdev", parsed("testdev://h"));
    // The spin box holds the schema's range: 9000 Hz (max 8000) cannot be typed; the last digit
    // is refused and the value stays in range.
    auto* rate = editorOf<QDoubleSpinBox>(form, "rate_hz");
    rate->setFocus();
    rate->selectAll();
    QTest::keyClicks(rate, "9000");
    QTest::keyClick(rate, Qt::Key_Enter);
    QVERIFY(rate->value() <= 8000.0);
    QCOMPARE(rate->value(), 900.0);
    QCOMPARE(form.settings().value("rate_hz").toDouble(), 900.0);
    // In mm: 150 mm is past offset_m's 0.1 m.
    auto* offset = editorOf<QDoubleSpinBox>(form, "offset_m");
    offset->setValue(150.0);
    QCOMPARE(offset->value(), 100.0);
    // The displayed bound gives the spec's bound exactly (360° -> 2 pi, not 2 pi + 1 ulp), so a
    // value at the edge is never refused for the conversion's last bit.
    auto* angle = editorOf<QDoubleSpinBox>(form, "angle_rad");
    angle->setValue(1e6);
    QCOMPARE(form.settings().value("angle_rad").toDouble(), kTwoPi);
    angle->setValue(-1e6);
    QCOMPARE(form.settings().value("angle_rad").toDouble(), -kTwoPi);
    QString error;
    QVERIFY2(!form.uri(&error).isEmpty(), qPrintable(error));
    // The schema is what refuses a value out of range, through the form's URI: the same
    // message, naming the field.
    QJsonObject bad = form.settings();
    bad.insert("rate_hz", 9000.0);
    try {
        deviceUri(testSchema(), "testdev", bad);
        QFAIL("9000 Hz accepted");
    } catch (const DeviceFactory::SettingsError& e) {
        QCOMPARE(QString::fromStdString(e.field()), QString("rate_hz"));
        QVERIFY2(QString(e.what()).contains("rate_hz: must be in 1..8000 Hz, got 9000"), e.what());
    }
}

void TestDeviceSettingsForm::schemaRefusalsAreShownNamingTheField() {
    DeviceSettingsForm form;
    form.show();
    const SettingsSchema schema = testSchema();
    form.setDevice("t", schema, "testdev", schema.defaults());
    QSignalSpy applied(&form, &DeviceSettingsForm::applyRequested);
    auto* apply = form.findChild<QPushButton*>("devices.settings.apply");
    // The required host, left empty: the schema's message, naming it; nothing applied.
    apply->click();
    QCOMPARE(applied.count(), 0);
    QString expected;
    try {
        schema.validate(form.settings());
    } catch (const DeviceFactory::SettingsError& e) {
        expected = QString::fromUtf8(e.what());
    }
    QCOMPARE(expected,
             QString("testdev settings: host: missing (a required setting: network address)"));
    QCOMPARE(form.errorText(), expected);
    QVERIFY(form.findChild<QLabel*>("devices.settings.error")->isVisibleTo(&form));
    QString field;
    QVERIFY(form.uri(nullptr, &field).isEmpty());
    QCOMPARE(field, QString("host"));
    // A string the spec's own check refuses.
    editorOf<QLineEdit>(form, "host")->setText("sensor.local");
    editorOf<QLineEdit>(form, "map")->setText("nonsense");
    apply->click();
    QCOMPARE(applied.count(), 0);
    QVERIFY2(form.errorText().contains("map") && form.errorText().contains("needs AXIS:DOF"),
             qPrintable(form.errorText()));
    QVERIFY(form.uri(nullptr, &field).isEmpty());
    QCOMPARE(field, QString("map"));
    // Fixed: applied, the error line cleared.
    editorOf<QLineEdit>(form, "map")->setText("Z:beta_1");
    apply->click();
    QCOMPARE(applied.count(), 1);
    QCOMPARE(applied.at(0).at(0).toString(), QString("testdev://sensor.local:49152?map=Z:beta_1"));
    QVERIFY(form.errorText().isEmpty());
    QVERIFY(!form.findChild<QLabel*>("devices.settings.error")->isVisibleTo(&form));
}

void TestDeviceSettingsForm::clearedFormHasNoEditors() {
    DeviceSettingsForm form;
    form.setDevice("t", testSchema(), "testdev", testSchema().defaults());
    QVERIFY(form.editor("rate_hz"));
    form.clearDevice("tracker: no plugin");
    QVERIFY(!form.hasDevice());
    QVERIFY(!form.editor("rate_hz"));
    QVERIFY(!form.findChild<QPushButton*>("devices.settings.apply")->isEnabled());
    QCoreApplication::sendPostedEvents(nullptr, QEvent::DeferredDelete);
    int editors = 0;
    for (QWidget* w : form.findChildren<QWidget*>())
        if (w->objectName().startsWith("devices.setting.")) ++editors;
    QCOMPARE(editors, 0);
    QString error;
    QVERIFY(form.uri(&error).isEmpty());
    QVERIFY(!error.isEmpty());
}

QTEST_MAIN(TestDeviceSettingsForm)
#include "tst_device_settings_form.moc"
