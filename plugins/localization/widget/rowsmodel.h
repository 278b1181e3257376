#pragma once
// The dataset table of the Localization page as a Qt item model: one row per
// dataset row with its split, reference point, the 13 features, the targets, the Table 1 flag
// and the rejection reason; a filter (all, train, test, relative, flagged, rejected).

#include <handeye/localize/datasetstore.h>

#include <QAbstractTableModel>

namespace handeye::localization {

class RowsModel : public QAbstractTableModel {
  Q_OBJECT
 public:
  enum class Filter { All, Train, Test, Relative, Flagged, Rejected };
  using QAbstractTableModel::QAbstractTableModel;

  /// Shows `data`'s rows that pass `filter`.
  void setDataset(localize::Dataset data, Filter filter = Filter::All);
  void setFilter(Filter filter);
  const localize::Dataset& dataset() const { return m_data; }
  /// The dataset row index shown at model row `row`.
  int sourceRow(int row) const { return m_visible.at(row); }

  int rowCount(const QModelIndex& parent = {}) const override;
  int columnCount(const QModelIndex& parent = {}) const override;
  QVariant data(const QModelIndex& index, int role) const override;
  QVariant headerData(int section, Qt::Orientation orientation, int role) const override;

 private:
  void refilter();
  localize::Dataset m_data;
  Filter m_filter = Filter::All;
  std::vector<int> m_visible;
};

}  // namespace handeye::localization
