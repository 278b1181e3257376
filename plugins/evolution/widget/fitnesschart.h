#pragma once
// The live fitness chart of the Evolution page: best and mean fitness per island and overall,
// over generations or evaluations, and the training / validation MCC of every new best.

#include <handeye/project/project.h>

#include <QChartView>
#include <QMap>
#include <QVector>

#include <map>

class QChart;
class QLineSeries;
class QScatterSeries;
class QValueAxis;

namespace handeye::evolution {

class FitnessChart : public QChartView {
  Q_OBJECT
 public:
  explicit FitnessChart(QWidget* parent = nullptr);

  /// Forgets everything shown (a new run is being watched).
  void clear();
  /// Adds stats rows of the watched run (in storage order).
  void addStats(const std::vector<project::GenerationStat>& stats);
  /// Adds new bests of the watched run.
  /// `withValidation` false (a run without validation images): no validation MCC points, whose
  /// stored 0 would read as a measured MCC of 0.
  void addBests(const std::vector<project::BestRecord>& bests, bool withValidation = true);
  /// Shows a second run's overall best curve for comparison (empty clears it).
  void setComparison(const QString& label, const std::vector<project::GenerationStat>& stats);
  /// X axis over evaluations (true) or generations (false).
  void setOverEvaluations(bool on);
  bool overEvaluations() const { return m_overEvaluations; }

  /// Points in the overall-best series (for tests and the status line).
  int overallPointCount() const;
  /// Number of island series with at least one point.
  int islandSeriesCount() const;
  /// Number of MCC points (training) shown.
  int bestPointCount() const;
  /// Number of validation MCC points shown.
  int validationPointCount() const;
  /// The x axis: its upper end and the distance between its labelled ticks, which sit on round
  /// numbers from 0 (1, 2 or 5 times a power of ten; at most six labels).
  double xAxisMax() const;
  double xTickInterval() const;

 private:
  struct Point {
    std::int64_t generation = 0;
    std::int64_t evaluations = 0;
    double value = 0.0;
  };
  struct Overall {
    std::int64_t evaluations = 0;
    double best = 1.0;
    double meanSum = 0.0;
    int islands = 0;
  };
  void rebuild();
  double x(const Point& p) const;
  void growAxis(double xValue);
  static std::vector<Point> overallBest(const std::vector<project::GenerationStat>& stats);

  QChart* m_chart = nullptr;
  QValueAxis* m_axisX = nullptr;
  QValueAxis* m_axisY = nullptr;
  QLineSeries* m_best = nullptr;
  QLineSeries* m_mean = nullptr;
  QLineSeries* m_compare = nullptr;
  QScatterSeries* m_trainMcc = nullptr;
  QScatterSeries* m_validationMcc = nullptr;
  QMap<int, QLineSeries*> m_islands;
  QMap<int, QVector<Point>> m_islandPoints;
  std::map<std::int64_t, Overall> m_overall;  // by generation
  QVector<Point> m_bestPoints, m_meanPoints, m_trainPoints, m_validationPoints, m_comparePoints;
  std::int64_t m_completeGeneration = -1;
  int m_islandCount = 0;
  double m_maxX = 1.0;
  bool m_overEvaluations = false;
};

}  // namespace handeye::evolution
