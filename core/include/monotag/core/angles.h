#pragma once
// Radians inside, degrees only in options and reports (docs/conventions.md).

namespace monotag {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadToDeg = 180.0 / kPi;
constexpr double kDegToRad = kPi / 180.0;

}  // namespace monotag
