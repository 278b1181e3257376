#include "rowsmodel.h"

#include <QBrush>
#include <QColor>

namespace handeye::localization {

using namespace handeye::localize;

namespace {
// Columns: row, split, point, v0..v12, p0..p2, flags, rejection.
constexpr int kFirstFeature = 3;
constexpr int kFirstTarget = kFirstFeature + kFeatures;
constexpr int kFlags = kFirstTarget + kTargets;
constexpr int kRejection = kFlags + 1;
}  // namespace

void RowsModel::setDataset(Dataset data, Filter filter) {
  beginResetModel();
  m_data = std::move(data);
  m_filter = filter;
  refilter();
  endResetModel();
}

void RowsModel::setFilter(Filter filter) {
  beginResetModel();
  m_filter = filter;
  refilter();
  endResetModel();
}

void RowsModel::refilter() {
  m_visible.clear();
  for (int i = 0; i < int(m_data.rows.size()); ++i) {
    const Sample& s = m_data.rows[i];
    bool keep = true;
    switch (m_filter) {
      case Filter::All: break;
      case Filter::Train: keep = s.rejection.empty() && s.split == Split::Train; break;
      case Filter::Test: keep = s.rejection.empty() && s.split == Split::Test; break;
      case Filter::Relative: keep = s.split == Split::Relative; break;
      case Filter::Flagged: keep = (s.flags & kOutsideLimits) != 0; break;
      case Filter::Rejected: keep = !s.rejection.empty(); break;
    }
    if (keep) m_visible.push_back(i);
  }
}

int RowsModel::rowCount(const QModelIndex& parent) const { return parent.isValid() ? 0 : int(m_visible.size()); }
int RowsModel::columnCount(const QModelIndex& parent) const { return parent.isValid() ? 0 : kRejection + 1; }

QVariant RowsModel::data(const QModelIndex& index, int role) const {
  if (!index.isValid() || index.row() >= int(m_visible.size())) return {};
  const int r = m_visible[index.row()];
  const Sample& s = m_data.rows[r];
  const int c = index.column();
  if (role == Qt::BackgroundRole) {
    if (!s.rejection.empty()) return QBrush(QColor(255, 225, 225));
    if (s.flags & kOutsideLimits) return QBrush(QColor(255, 245, 200));
    return {};
  }
  if (role == Qt::ToolTipRole && c == kFlags && (s.flags & kOutsideLimits))
    return QStringLiteral("a feature lies outside the Table 1 limits (kept)");
  if (role != Qt::DisplayRole) return {};
  if (c == 0) return r + 1;
  if (c == 1) return QString::fromLatin1(splitName(s.split));
  if (c == 2) return s.point < 0 ? QVariant() : QVariant(s.point);
  if (c >= kFirstFeature && c < kFirstTarget) {
    if (!s.rejection.empty() && c < kFirstFeature + 4) return QStringLiteral("-");
    return QString::number(s.v[c - kFirstFeature], 'f', c < kFirstFeature + 4 ? 1 : 2);
  }
  if (c >= kFirstTarget && c < kFlags) {
    if (m_data.axes() == 2 && c == kFirstTarget + 2) return QString::number(s.p[2], 'f', 3);
    return QString::number(s.p[c - kFirstTarget], 'f', 3);
  }
  if (c == kFlags) return (s.flags & kOutsideLimits) ? QStringLiteral("outside limits") : QString();
  if (c == kRejection) return QString::fromStdString(s.rejection);
  return {};
}

QVariant RowsModel::headerData(int section, Qt::Orientation orientation, int role) const {
  if (orientation != Qt::Horizontal) return {};
  if (role == Qt::ToolTipRole && section >= kFirstFeature && section < kFirstTarget)
    return QString::fromLatin1(featureLabels()[section - kFirstFeature]);
  if (role != Qt::DisplayRole) return {};
  if (section == 0) return QStringLiteral("row");
  if (section == 1) return QStringLiteral("split");
  if (section == 2) return QStringLiteral("point");
  if (section >= kFirstFeature && section < kFirstTarget) return QString::fromLatin1(featureNames()[section - kFirstFeature]);
  if (section >= kFirstTarget && section < kFlags) return QString::fromLatin1(targetNames()[section - kFirstTarget]);
  if (section == kFlags) return QStringLiteral("flags");
  if (section == kRejection) return QStringLiteral("rejection");
  return {};
}

}  // namespace handeye::localization
