#pragma once
/// Estimator and filter settings: Algorithm 1's scheme (midpoint2 by default, paper selectable)
/// and links per segment, which model runs (Algorithm 1, the inverse Cosserat model or both),
/// the wrench low-pass filter, and a button that asks for a sensor tare. The value it edits,
/// EstimatorSettings, with its defaults and ranges, is in common/estimator_settings.h.

#include <QMetaType>
#include <QWidget>

#include "common/estimator_settings.h"  // the value edited, EstimatorSettings

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QGroupBox;
class QSpinBox;

namespace ctr::ui {

class EstimatorSettingsWidget : public QWidget {
    Q_OBJECT

public:
    static constexpr int kMinLinks = EstimatorSettings::kMinLinks;
    static constexpr int kMaxLinks = EstimatorSettings::kMaxLinks;
    static constexpr int kMinOrder = EstimatorSettings::kMinOrder;
    static constexpr int kMaxOrder = EstimatorSettings::kMaxOrder;
    static constexpr double kMinCutoffHz = EstimatorSettings::kMinCutoffHz;
    static constexpr double kDefaultMaxCutoffHz = EstimatorSettings::kMaxCutoffHz;

    explicit EstimatorSettingsWidget(QWidget* parent = nullptr);

    /// Shows s (values outside the controls' ranges are clamped). Emits nothing.
    void setSettings(const EstimatorSettings& s);
    EstimatorSettings settings() const;

    /// Caps the cutoff below half the wrench sample rate (Hz), as ButterworthDesign requires.
    void setSampleRateHz(double sampleRateHz);

signals:
    /// The user changed any setting; carries all of them.
    void settingsChanged(const ctr::ui::EstimatorSettings& settings);
    /// The user pressed "Tare sensor": take the current reading as the sensor's bias.
    void tareRequested();

private:
    void changed();

    QComboBox* m_scheme = nullptr;
    QSpinBox* m_links = nullptr;
    QCheckBox* m_gravity = nullptr;
    QComboBox* m_model = nullptr;
    QGroupBox* m_filter = nullptr;
    QSpinBox* m_order = nullptr;
    QDoubleSpinBox* m_cutoff = nullptr;
    bool m_filling = false;
};

}  // namespace ctr::ui

Q_DECLARE_METATYPE(ctr::ui::EstimatorSettings)
