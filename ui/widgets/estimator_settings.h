#pragma once
/// Estimator and filter settings: Algorithm 1's scheme and links per segment, which model runs
/// (Algorithm 1, the inverse Cosserat model or both), the wrench low-pass filter, and a button
/// that asks for a sensor tare.

#include <QMetaType>
#include <QWidget>

#include "ctr/estimator.h"
#include "ctr/snapshot.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QGroupBox;
class QSpinBox;

namespace ctr::ui {

/// Everything the widget edits, as one value (passed whole over queued signals).
struct EstimatorSettings {
    ctr::EstimatorOptions estimator;  ///< scheme, links per segment, gravity
    ctr::EstimatorModel model = ctr::EstimatorModel::Algorithm1;
    bool filterOn = true;
    int filterOrder = 5;           ///< 1..8; the paper used 5
    double filterCutoffHz = 30.0;  ///< Hz, must stay below half the sample rate

    bool operator==(const EstimatorSettings& o) const {
        return estimator.linksPerSegment == o.estimator.linksPerSegment &&
               estimator.scheme == o.estimator.scheme && estimator.gravity == o.estimator.gravity &&
               model == o.model && filterOn == o.filterOn && filterOrder == o.filterOrder &&
               filterCutoffHz == o.filterCutoffHz;
    }
    bool operator!=(const EstimatorSettings& o) const { return !(*this == o); }
};

class EstimatorSettingsWidget : public QWidget {
    Q_OBJECT

public:
    static constexpr int kMinLinks = 1;
    static constexpr int kMaxLinks = 1000;
    static constexpr int kMinOrder = 1;  ///< ctr::ButterworthDesign's range
    static constexpr int kMaxOrder = 8;
    static constexpr double kMinCutoffHz = 0.1;
    static constexpr double kDefaultMaxCutoffHz = 4000.0;  ///< below Nyquist at 8 kHz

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
