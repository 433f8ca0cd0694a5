#include "export/session_pictures.h"

#include <QFileInfo>

#include <stdexcept>

#include "ctr/session.h"
#include "export/session_estimate.h"

namespace ctr::ui {

namespace {

CameraPreset presetOf(ReportCamera c) {
    switch (c) {
        case ReportCamera::Iso:
            return CameraPreset::Iso;
        case ReportCamera::Front:
            return CameraPreset::Front;
        case ReportCamera::Side:
            return CameraPreset::Side;
        case ReportCamera::Top:
            return CameraPreset::Top;
    }
    return CameraPreset::Iso;
}

}  // namespace

SessionPictures::SessionPictures(session::Session& s)
    : m_session(s), m_settings(session::settingsOf(s)), m_scene(std::make_unique<SceneRenderer>()),
      m_name(QFileInfo(QString::fromStdString(s.dir())).fileName()) {
    m_scene->setRobot(s.info().robot);
}

SessionPictures::~SessionPictures() = default;

QImage SessionPictures::scene(double t, CameraPreset camera, const QSize& size, QString* error) {
    const SessionEstimate e = estimateAtSessionTime(m_session, t, m_settings);
    m_scene->showSnapshot(e.snapshot());
    ExportOptions o;
    o.size = size;
    o.camera = camera;
    o.timestamp = t;
    return m_scene->render(o, error);
}

WrenchFigure SessionPictures::plots(double t0, double t1, const QSize& size) {
    SessionPlotRequest r;
    r.fromT = t0;
    r.toT = t1;
    r.size = size;
    if (m_fixedRanges) {
        r.range[0] = m_ranges[0];
        r.range[1] = m_ranges[1];
    }
    return figureFromSession(m_session, r);
}

void SessionPictures::setPlotRanges(double t0, double t1) {
    m_fixedRanges = false;
    const WrenchFigure whole = plots(t0, t1, QSize(800, 450));
    for (std::size_t k = 0; k < whole.plots.size() && k < 2; ++k)
        m_ranges[static_cast<int>(whole.plots[k])] = whole.view.range[static_cast<int>(whole.plots[k])];
    m_fixedRanges = true;
}

VideoProducers SessionPictures::videoProducers(double windowS) {
    VideoProducers p;
    p.scene = [this](double t, QSize size) {
        QString why;
        QImage img = scene(t, CameraPreset::Iso, size, &why);
        if (img.isNull()) throw std::runtime_error("3D view: " + why.toStdString());
        return img;
    };
    p.plots = [this, windowS](double t, QSize size) {
        // The last windowS seconds up to t, scrolling (empty on the left before the first).
        return renderWrenchFigure(plots(t - windowS, t, size));
    };
    p.label = m_name;
    return p;
}

ScenePainter SessionPictures::reportScene() {
    return [this](double t, ReportCamera camera, QSize size) { return scene(t, presetOf(camera), size); };
}

WrenchPlotPainter SessionPictures::reportPlots() {
    return [this](QPainter& painter, const QRectF& area, double t0, double t1) {
        const WrenchFigure f = plots(t0, t1, area.size().toSize());
        painter.save();
        painter.translate(area.topLeft());
        paintWrenchFigure(painter, f);
        painter.restore();
    };
}

}  // namespace ctr::ui
