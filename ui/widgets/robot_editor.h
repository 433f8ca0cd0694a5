#pragma once
/// Editor for the robot's tubes: a table in the units an operator reads off a drawing (mm, GPa,
/// 1/m, %), checked by ctr::validateRobot, opened from and saved to the robot JSON files
/// (shared/spec/robot.schema.md). What the table does not show (sensor calibration, base pose,
/// gravity) is kept from the robot last set or loaded.

#include <QString>
#include <QWidget>

#include "ctr/robot.h"
#include "widgets/metatypes.h"

class QLabel;
class QLineEdit;
class QPushButton;
class QTableWidget;
class QTableWidgetItem;

namespace ctr::ui {

class RobotEditor : public QWidget {
    Q_OBJECT

public:
    /// Table columns. Radius is derived from the curvature and read-only.
    enum Column {
        Name,
        OuterDiameter,  ///< mm
        InnerDiameter,  ///< mm
        Straight,       ///< mm
        Curved,         ///< mm
        Curvature,      ///< 1/m
        Radius,         ///< mm, 1 / curvature
        Youngs,         ///< GPa
        Poisson,        ///< -
        Density,        ///< kg/m^3
        MaxStrain,      ///< %, of the schema's max_strain (a fraction): 3 for 0.03
        ColumnCount
    };

    explicit RobotEditor(QWidget* parent = nullptr);

    /// Fills the table (tube 1, the innermost, in the first row). Clears any shown error.
    void setRobot(const ctr::Robot& robot);
    /// The robot described by the table, SI. A cell that is not a number gives NaN (validate()
    /// names it). Unedited cells return exactly the values setRobot() was given.
    ctr::Robot robot() const;

    /// Checks the table with ctr::validateRobot. On failure writes a message naming the tube,
    /// the column and the schema field to *error, shows it under the table and marks the cell.
    bool validate(QString* error = nullptr);
    /// validate(), then emits robotChanged. Returns false (nothing emitted) if invalid.
    bool apply(QString* error = nullptr);

    /// Reads a robot file into the table (not applied). On failure the table is unchanged and
    /// the file's error (file, field, reason) is in *error and shown.
    bool loadFile(const QString& path, QString* error = nullptr);
    /// Validates, then writes the robot file. On failure *error says why.
    bool saveFile(const QString& path, QString* error = nullptr);

    /// Appends an outermost tube (a valid guess from the current outer tube).
    void addTube();
    /// Removes `row` (0-based), or the selected row, or the last one when row < 0.
    void removeTube(int row = -1);

    QTableWidget* table() const { return m_table; }
    /// The message shown inline; empty when the last check passed.
    QString errorText() const;

signals:
    void robotChanged(const ctr::Robot& robot);

private:
    void setTube(int row, const ctr::Tube& tube);
    void setNumber(int row, int column, double si);
    /// The SI value of a numeric cell; NaN if it does not parse.
    double number(int row, int column, bool* ok = nullptr) const;
    void updateRadius(int row);
    void showError(const QString& message, int row, int column);
    void clearError();
    void updateButtons();
    void openDialog();
    void saveDialog();

    ctr::Robot m_base;  ///< carries the fields the table does not edit
    QLineEdit* m_name = nullptr;
    QTableWidget* m_table = nullptr;
    QLabel* m_error = nullptr;
    QPushButton* m_add = nullptr;
    QPushButton* m_remove = nullptr;
    int m_markedRow = -1, m_markedColumn = -1;
    bool m_filling = false;
};

}  // namespace ctr::ui
