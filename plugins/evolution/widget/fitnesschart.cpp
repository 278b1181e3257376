#include "fitnesschart.h"

#include <handeye/common/numbers.h>

#include <QChart>
#include <QLegend>
#include <QLegendMarker>
#include <QLineSeries>
#include <QPen>
#include <QScatterSeries>
#include <QValueAxis>

#include <algorithm>
#include <cmath>

namespace handeye::evolution {

FitnessChart::FitnessChart(QWidget* parent) : QChartView(parent) {
  m_chart = new QChart();
  m_chart->setTitle(tr("Fitness (1 - |MCC|) and MCC of each new best"));
  m_chart->legend()->setAlignment(Qt::AlignBottom);
  m_axisX = new QValueAxis(m_chart);
  m_axisY = new QValueAxis(m_chart);
  m_axisX->setTitleText(tr("generation"));
  m_axisX->setLabelFormat("%.0f");
  // Ticks on round numbers (0, 200, 400 ... rather than fifths of the range: 0, 168, 336 ...).
  m_axisX->setTickType(QValueAxis::TicksDynamic);
  m_axisX->setTickAnchor(0.0);
  m_axisY->setRange(0.0, 1.0);
  m_axisY->setTitleText(tr("fitness / MCC"));
  m_chart->addAxis(m_axisX, Qt::AlignBottom);
  m_chart->addAxis(m_axisY, Qt::AlignLeft);

  auto addLine = [this](const QString& name, const QColor& color, qreal width, Qt::PenStyle style) {
    auto* s = new QLineSeries(m_chart);
    s->setName(name);
    QPen pen(color);
    pen.setWidthF(width);
    pen.setStyle(style);
    s->setPen(pen);
    m_chart->addSeries(s);
    s->attachAxis(m_axisX);
    s->attachAxis(m_axisY);
    return s;
  };
  m_best = addLine(tr("best (all islands)"), QColor(20, 90, 200), 2.5, Qt::SolidLine);
  m_mean = addLine(tr("mean (all islands)"), QColor(120, 120, 120), 1.5, Qt::DashLine);
  m_compare = addLine(tr("compared run: best"), QColor(200, 60, 160), 2.0, Qt::DotLine);
  auto addScatter = [this](const QString& name, const QColor& color) {
    auto* s = new QScatterSeries(m_chart);
    s->setName(name);
    s->setColor(color);
    s->setMarkerSize(8.0);
    m_chart->addSeries(s);
    s->attachAxis(m_axisX);
    s->attachAxis(m_axisY);
    return s;
  };
  m_trainMcc = addScatter(tr("training MCC of new best"), QColor(30, 160, 60));
  m_validationMcc = addScatter(tr("validation MCC of new best"), QColor(210, 160, 0));
  setChart(m_chart);
  rebuild();
  setRenderHint(QPainter::Antialiasing);
  setMinimumHeight(260);
}

void FitnessChart::clear() {
  for (auto* s : m_islands) {
    m_chart->removeSeries(s);
    delete s;
  }
  m_islands.clear();
  m_islandPoints.clear();
  m_overall.clear();
  m_bestPoints.clear();
  m_meanPoints.clear();
  m_trainPoints.clear();
  m_validationPoints.clear();
  m_completeGeneration = -1;
  m_islandCount = 0;
  m_maxX = 1.0;
  rebuild();
}

double FitnessChart::x(const Point& p) const {
  return m_overEvaluations ? static_cast<double>(p.evaluations)
                           : static_cast<double>(p.generation);
}

void FitnessChart::growAxis(double xValue) {
  if (xValue > m_maxX) m_maxX = xValue;
  const double top = std::max(1.0, m_maxX * 1.05);
  m_axisX->setRange(0.0, top);
  m_axisX->setTickInterval(std::max(1.0, numbers::niceStep(top)));  // whole generations
}

double FitnessChart::xAxisMax() const { return m_axisX->max(); }
double FitnessChart::xTickInterval() const { return m_axisX->tickInterval(); }

void FitnessChart::addStats(const std::vector<project::GenerationStat>& stats) {
  if (stats.empty()) return;
  for (const auto& s : stats) {
    Point p{s.generation, s.evaluations, s.bestFitness};
    m_islandPoints[s.island].push_back(p);
    QLineSeries*& series = m_islands[s.island];
    if (!series) {
      series = new QLineSeries(m_chart);
      series->setName(tr("island %1").arg(s.island));
      QPen pen(QColor::fromHsv((s.island * 47) % 360, 90, 200));
      pen.setWidthF(1.0);
      series->setPen(pen);
      m_chart->addSeries(series);
      series->attachAxis(m_axisX);
      series->attachAxis(m_axisY);
      m_islandCount = std::max(m_islandCount, s.island + 1);
      // Island curves are context, not the story: keep the legend for the overall curves.
      const auto markers = m_chart->legend()->markers(series);
      for (auto* m : markers) m->setVisible(false);
    }
    series->append(x(p), p.value);
    growAxis(x(p));
    Overall& o = m_overall[s.generation];
    o.best = o.islands == 0 ? s.bestFitness : std::min(o.best, s.bestFitness);
    o.meanSum += s.meanFitness;
    o.evaluations = std::max(o.evaluations, s.evaluations);
    ++o.islands;
  }
  // A generation is complete when every island reported it (epochs are stored whole).
  for (auto it = m_overall.upper_bound(m_completeGeneration); it != m_overall.end(); ++it) {
    if (it->second.islands < m_islandCount) break;
    Point best{it->first, it->second.evaluations, it->second.best};
    Point mean{it->first, it->second.evaluations, it->second.meanSum / it->second.islands};
    if (!m_bestPoints.isEmpty()) best.value = std::min(best.value, m_bestPoints.back().value);
    m_bestPoints.push_back(best);
    m_meanPoints.push_back(mean);
    m_best->append(x(best), best.value);
    m_mean->append(x(mean), mean.value);
    m_completeGeneration = it->first;
  }
}

void FitnessChart::addBests(const std::vector<project::BestRecord>& bests, bool withValidation) {
  for (const auto& b : bests) {
    Point t{b.generation, b.evaluations, b.trainMcc};
    Point v{b.generation, b.evaluations, b.validationMcc};
    m_trainPoints.push_back(t);
    m_trainMcc->append(x(t), t.value);
    if (withValidation) {
      m_validationPoints.push_back(v);
      m_validationMcc->append(x(v), v.value);
    }
    growAxis(x(t));
  }
}

std::vector<FitnessChart::Point> FitnessChart::overallBest(
    const std::vector<project::GenerationStat>& stats) {
  std::map<std::int64_t, Point> byGeneration;
  for (const auto& s : stats) {
    auto [it, inserted] = byGeneration.try_emplace(s.generation, Point{s.generation, s.evaluations, s.bestFitness});
    if (!inserted) {
      it->second.value = std::min(it->second.value, s.bestFitness);
      it->second.evaluations = std::max(it->second.evaluations, s.evaluations);
    }
  }
  std::vector<Point> out;
  for (auto& [g, p] : byGeneration) {
    if (!out.empty()) p.value = std::min(p.value, out.back().value);
    out.push_back(p);
  }
  return out;
}

void FitnessChart::setComparison(const QString& label,
                                 const std::vector<project::GenerationStat>& stats) {
  m_comparePoints.clear();
  for (const auto& p : overallBest(stats)) m_comparePoints.push_back(p);
  m_compare->setName(label.isEmpty() ? tr("compared run: best") : label);
  rebuild();
}

void FitnessChart::setOverEvaluations(bool on) {
  if (on == m_overEvaluations) return;
  m_overEvaluations = on;
  m_axisX->setTitleText(on ? tr("evaluations") : tr("generation"));
  rebuild();
}

void FitnessChart::rebuild() {
  m_maxX = 1.0;
  auto fill = [this](QXYSeries* s, const QVector<Point>& pts) {
    QList<QPointF> list;
    list.reserve(pts.size());
    for (const auto& p : pts) {
      list.append(QPointF(x(p), p.value));
      m_maxX = std::max(m_maxX, x(p));
    }
    s->replace(list);
  };
  fill(m_best, m_bestPoints);
  fill(m_mean, m_meanPoints);
  fill(m_trainMcc, m_trainPoints);
  fill(m_validationMcc, m_validationPoints);
  fill(m_compare, m_comparePoints);
  // The comparison curve has a legend entry only while a run is being compared.
  for (auto* marker : m_chart->legend()->markers(m_compare)) marker->setVisible(!m_comparePoints.isEmpty());
  for (auto it = m_islands.begin(); it != m_islands.end(); ++it) fill(it.value(), m_islandPoints[it.key()]);
  growAxis(m_maxX);
}

int FitnessChart::overallPointCount() const { return static_cast<int>(m_best->count()); }

int FitnessChart::islandSeriesCount() const {
  int n = 0;
  for (auto* s : m_islands) n += s->count() > 0 ? 1 : 0;
  return n;
}

int FitnessChart::bestPointCount() const { return static_cast<int>(m_trainMcc->count()); }

int FitnessChart::validationPointCount() const { return static_cast<int>(m_validationMcc->count()); }

}  // namespace handeye::evolution
