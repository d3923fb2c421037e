/*
 * core/io/vtu.h - VTK XML output for ParaView: the sampled limit surface
 * (UnstructuredGrid), the control net, and PVD collections of such files.
 *
 * Format.  VTK XML (version 1.0), byte_order = the host's, header_type
 * UInt64, every array in one <AppendedData encoding="raw"> block after the
 * XML: for each array a UInt64 byte count followed by the raw values, in the
 * order the arrays are listed (each DataArray's `offset` is the position of
 * its byte count after the '_' that opens the block).  Real data is Float64;
 * connectivity and offsets Int64; cell types and flags UInt8.
 *
 * Files are written atomically: into a temporary file next to `path`
 * (".<name>.tmp.XXXXXX" in the same directory), flushed, fsynced and renamed
 * over `path`.  On any error the temporary is removed and `path` is left as
 * it was: never a partial file.  Parent directories are not created.  Error
 * messages name the path and the system's reason ("cannot write VTU file
 * 'out/x.vtu': No such file or directory").
 */
#ifndef LCEM_VTU_H
#define LCEM_VTU_H

#include "lcem/common.h"
#include "io/outfile.h"
#include "fem/sample.h"
#include "scene/scene.h"

#include <stdio.h>

/* The limit surface: smp->npoints points at the deformed positions x (m),
 * 2 (nu-1)(nv-1) triangles (VTK_TRIANGLE), each lattice square split along
 * its (1,1) diagonal like the mesh.  PointData, in this order:
 *   "X_ref"   3  the reference point (X1, X2, 0) (m)
 *   "normal"  3  unit normal of the deformed surface
 *   every field of the sample, under its own name ("displacement",
 *   "energy_density.<label>", "<label>.<field>") with its own units (see
 *   sample.h); 2-component fields (vectors of the reference plane, e.g. a
 *   director_ref) are written as 3-component vectors with a 0 third
 *   component so that ParaView can glyph and warp with them.
 * Non-finite values (an inverted element's +inf density) are written as is.
 * Field names are XML-escaped.  smp is only read. */
int lcem_write_vtu(const char *path, const lcem_sample *smp, lcem_error *err);

/* The control net: every control point of the scene including the ghost
 * ring, (nx + 3)(ny + 3) points in node order (lcem_mesh_node: i fastest,
 * i = -1 .. nx+1, j = -1 .. ny+1), at their current positions (m); one
 * VTK_QUAD per lattice square (i, j) .. (i+1, j+1), except the two squares
 * that touch a ghost corner belonging to no patch (lcem_mesh_node_used).
 * PointData:
 *   "ghost"         UInt8  1 for ghost-ring points, 0 for nodes of the sheet
 *   "used"          UInt8  0 for the two unused ghost corners, else 1
 *   "index"         Int32 x 2  the lattice indices (i, j)
 *   "X_ref"         Float64 x 3  the reference control point (m)
 *   "displacement"  Float64 x 3  x - X_ref (m)
 * The control points are not on the surface (a box-spline net does not
 * interpolate); compare with the sampled surface, not with the mesh. */
int lcem_write_net_vtu(const char *path, const lcem_scene *s, lcem_error *err);

/* A PVD collection of n >= 1 datasets: files[k] at time times[k] (finite;
 * times == NULL: 0, 1, .., n-1).  The file names are written as given;
 * ParaView resolves relative names against the PVD file's directory.  The
 * files need not exist yet. */
int lcem_write_pvd(const char *path, const char *const *files, const double *times, int n, lcem_error *err);

#endif
