// What a cell's plan needs that does not depend on the view: validity, the scalar range's largest
// tau, the Jacobian bound, a bounding sphere, and the integrals of tau over the cell (eq. 8 without
// the view's density), each with a proven error bound. Computed once per dataset and transfer
// function and kept when it fits the memory budget (cell_cache.h); a new camera then only redoes the
// view-dependent part (particle_generator.h). A pure function of the cell's own nodes, values and type
// and of the optical-depth table, so the same cell gives the same summary in any partition, on any rank.
//
// The integrals: T = integral of tau(s(x)) dV and D = integral of tau(s(x)) (x - c) dV, c the mean of
// the nodes. Where the cell's scalar range lies inside one analytic piece of tau (tau_polynomial.h),
// tau is replaced by a polynomial P with a proven error and the integrals of P are exact:
// tetrahedra in closed form (moments of the uniform distribution on a simplex), other cells by a
// tensor Gauss rule of n points per parametric axis (the wedge's triangle by the collapsed, Duffy,
// map), exact for P(s) |det J| (x - c) because s, x and det J are polynomials of low degree per axis.
// A piece rising to full opacity counts as one where alpha stays below 1 - 1e-9 over the range
// (OpticalDepthTable::segmentOver). Otherwise (a transfer-function point, step or spike inside the
// range, or alpha reaching 1): T exact for tetrahedra (tetMean) and D only bounded; hexahedra and
// pyramids by the line rule (adaptive_count.h's lineMoments: exact integrals along lines, Simpson's
// rule across, to a relative tolerance that any frame's count can use; its claim is a convergence
// estimate, not a proof), which also takes those whose quartic is coarser than that tolerance (a wide
// range where tau curves strongly, alpha near 1) if its claim is smaller; where the rule does not
// settle them, and for wedges, the polynomial's claim if there is one, else none (infinite errors),
// so the frame's count subdivides them with the view's density and its own tolerance.
#pragma once

#include <cmath>
#include <cstdint>

#include <glm/vec3.hpp>

#include "common/model/mesh.h"
#include "compute/model/cell_map.h"
#include "compute/model/optical_depth_table.h"

namespace tessera {

struct CellSummary {
  enum class Status : uint8_t { Unset = 0, Ok, NonFinite, Empty, Invalid };
  // The sphere around the mean of the nodes (relative to the cell's first node) that contains the
  // cell: every point of the cell is within `radius` of `center` (the cell is inside its nodes' hull).
  float center[3] = {0, 0, 0};
  float radius = 0;
  float tau_max = 0;  // >= the largest tau over the cell's scalar range
  // Tetrahedra: the volume; other cells: >= det J over the parametric domain (the Bernstein bound, or a
  // hexahedron's Hadamard bound until it is validated).
  float jacobian = 0;
  // T, with |T_true - T| <= integral_error (T_true: of the table's tau; proven where a polynomial of tau
  // is used, a convergence estimate with the count's margin where the line rule crosses a feature). Where the
  // error is infinite (no claim: the count decides; or the integrals not computed yet) a one-point estimate,
  // tau at the mean node value times the volume (hexahedra: det J at the centre): only for the statistics'
  // expected count of cells settled by the bound of N, which never compute N.
  float integral = 0;
  float integral_error = INFINITY;
  float moment[3] = {0, 0, 0};  // D, with |D_true - D| <= moment_error (Euclidean norm)
  float moment_error = 0;
  Status status = Status::Unset;
  // The integrals (T, D and their errors) have been computed: a cache fills a slot's shape first and
  // its integrals only when a frame needs the cell's N (a cell settled by the bound of N never does).
  bool integrals = false;
  // det J's Bernstein test has run: `status` is final and `jacobian` the Bernstein bound. The shape
  // pass leaves it to `validateShape` for hexahedra, whose `jacobian` is then Hadamard's cheap bound
  // (geom::hexDetBound): enough for the bound of N, which settles most cells as drawing nothing, and
  // those never need their validity (an invalid cell draws nothing either).
  bool validated = false;
  // Hexahedra and pyramids across a feature of tau, whose integrals came from the line rule: the split
  // exact sampling starts from, as the full count's (0 otherwise).
  uint8_t subdivision = 0;
  bool ok() const { return status == Status::Ok; }
};

// Summarises cell `cell` of `part` (nodes, values and type only).
void summarizeCell(const Partition& part, size_t cell, const OpticalDepthTable& tau, CellSummary& out);
// The same in steps: the shape (status, sphere, tau_max, jacobian; cheap), then, for a cell whose
// status is Ok, its validation (a no-op once validated; summarizeIntegrals validates first) and its
// integrals: the costly parts, which a cell drawing no particle can skip. Validation may set the status
// to Invalid.
void summarizeShape(const GatheredCell& cell, const OpticalDepthTable& tau, CellSummary& out);
void validateShape(const GatheredCell& cell, CellSummary& out);
void summarizeIntegrals(const GatheredCell& cell, const OpticalDepthTable& tau, CellSummary& out);

}  // namespace tessera
