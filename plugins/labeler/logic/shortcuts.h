#pragma once
// The labeler's keyboard and mouse bindings: one table that both the page's shortcuts and its
// F1 help overlay read, so the help can never disagree with what the keys do. No Qt.

#include <array>

namespace handeye::labeler {

/// What a binding does; the page maps each to a handler.
enum class Action {
  PreviousImage, NextImage, Brush, Eraser, PolygonFill, PolygonErase, FloodFill, GrabCut,
  SmallerBrush, LargerBrush, ToggleMask, TogglePrediction, Fit, Help, Undo, Redo,
  ClosePolygon, CancelPolygon, NextUnlabelled, Zoom, BrushSizeWheel, Pan, Paint
};

/// One binding. `keys` are QKeySequence portable strings separated by ", " when `isKey`;
/// otherwise a mouse gesture described for the help only.
struct Binding {
  Action action;
  const char* keys;
  const char* description;
  bool isKey;
};

/// Every binding of the page, in the order the help lists them.
inline constexpr std::array<Binding, 23> kBindings{{
    {Action::PreviousImage, "A, PgUp", "previous image", true},
    {Action::NextImage, "D, PgDown", "next image", true},
    {Action::NextUnlabelled, "N", "next image without a mask of the class", true},
    {Action::Brush, "B", "brush tool", true},
    {Action::Eraser, "E", "eraser tool", true},
    {Action::PolygonFill, "P", "polygon fill tool (click points)", true},
    {Action::PolygonErase, "O", "polygon erase tool (click points)", true},
    {Action::FloodFill, "G", "flood fill by colour similarity (right click erases)", true},
    {Action::GrabCut, "C", "GrabCut: left stroke foreground, right stroke background", true},
    {Action::SmallerBrush, "[", "smaller brush", true},
    {Action::LargerBrush, "]", "larger brush", true},
    {Action::ToggleMask, "M", "show / hide the mask", true},
    {Action::TogglePrediction, "R", "show / hide the filter prediction", true},
    {Action::Fit, "F", "fit the image to the window", true},
    {Action::Help, "F1, ?", "show / hide this help", true},
    {Action::Undo, "Ctrl+Z", "undo", true},
    {Action::Redo, "Ctrl+Shift+Z, Ctrl+Y", "redo", true},
    {Action::ClosePolygon, "Return, Enter", "close the polygon (or double-click)", true},
    {Action::CancelPolygon, "Esc", "cancel the polygon / GrabCut strokes", true},
    {Action::Zoom, "Wheel", "zoom around the cursor", false},
    {Action::BrushSizeWheel, "Ctrl+Wheel", "brush size", false},
    {Action::Pan, "Space+Drag, Middle drag", "pan", false},
    {Action::Paint, "Left / Right button", "paint with the tool / erase (brush)", false},
}};

/// The keys of `action` ("" when it has none), for tooltips.
inline const char* keysOf(Action action) {
  for (const Binding& b : kBindings)
    if (b.action == action) return b.keys;
  return "";
}

}  // namespace handeye::labeler
