//! The case file's reference as data: every section, key, type, default and unit, in one table
//! ([`SCHEMA`]) beside the parser ([`crate::case`]), printed by `rbsm schema` (plain text) and
//! `rbsm schema --markdown` (the reference block of `docs/src/case-file.md`).
//!
//! The tests hold the table to the parser: the keys of every section and of every `kind` of a
//! tagged table are the ones serde accepts (read from its "unknown field" message), the `kind`
//! values and string choices the ones it knows ("unknown variant"), a required key is missing
//! without it, and a key with a default resolves to that default when it is left out.
//!
//! The parameters of `[kinematics.<id>]` come from the kinematics registry
//! (`rbsm_kinematics::registry`), the one table of them.

use std::fmt::Write as _;

/// The type of a key's value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ty {
    /// A plain value, as written in the reference (`float`, `` `[x, y]` ``, …).
    Value(&'static str),
    /// One of these strings.
    Choice(&'static [&'static str]),
    /// A list of these strings.
    Choices(&'static [&'static str]),
    /// The `kind` of a tagged table: the entry's own [`Entry::kind`].
    Tag,
    /// A table, the section of that name.
    Table(&'static str),
    /// An array of tables, the section of that name.
    Tables(&'static str),
}

/// What a key left out of the case file means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Absent {
    /// It must be given.
    Required,
    /// This value (TOML), filled in when the case is read or resolved.
    Value(&'static str),
    /// Nothing: the key is simply not there (its meaning says what that does).
    None,
    /// The table may be left out; its keys' defaults apply.
    Optional,
    /// A rule applied when the case is resolved (e.g. `0.8 s`), checked key by key by the tests.
    Rule(&'static str),
}

/// One key of one section (or of one `kind` of a tagged section).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Entry {
    /// The section as written in a case file (`[material]`, `[[conditions]]`,
    /// `[parts.<name>]`); empty for the top level.
    pub section: &'static str,
    /// The `kind` of a tagged section this key belongs to.
    pub kind: Option<&'static str>,
    /// The key (`kind` itself, with [`Ty::Tag`], describes the variant).
    pub key: &'static str,
    /// Its type.
    pub ty: Ty,
    /// What leaving it out means.
    pub absent: Absent,
    /// Its unit (empty when it has none).
    pub unit: &'static str,
    /// One line of meaning.
    pub meaning: &'static str,
}

const fn key(
    section: &'static str,
    kind: Option<&'static str>,
    key: &'static str,
    ty: Ty,
    absent: Absent,
    unit: &'static str,
    meaning: &'static str,
) -> Entry {
    Entry {
        section,
        kind,
        key,
        ty,
        absent,
        unit,
        meaning,
    }
}

/// The `kind` entry of a tagged section: the variant and its description.
const fn variant(section: &'static str, kind: &'static str, meaning: &'static str) -> Entry {
    key(
        section,
        Some(kind),
        "kind",
        Ty::Tag,
        Absent::Required,
        "",
        meaning,
    )
}

use Absent::{None as Nothing, Optional, Required, Rule, Value as Is};
use Ty::{Choice, Choices, Table, Tables, Tag, Value as V};

const TOP: &str = "";
const MATERIAL: &str = "[material]";
const DAMAGE: &str = "[material.damage]";
const DOMAIN: &str = "[domain]";
const HOLES: &str = "[[domain.holes]]";
const TESSELLATION: &str = "[tessellation]";
const REFINE: &str = "[[tessellation.refine]]";
const KINEMATICS: &str = "[kinematics]";
/// The section of one kinematics' parameters, rendered from the registry.
pub const KINEMATICS_PARAMS: &str = "[kinematics.<id>]";
const PARTS: &str = "[parts.<name>]";
const CONDITIONS: &str = "[[conditions]]";
const OUTPUT: &str = "[output]";
const ANALYSIS: &str = "[analysis]";
const ENSEMBLE: &str = "[ensemble]";
const REFERENCE: &str = "[ensemble.reference]";
const MESOSTRUCTURE: &str = "[mesostructure]";
const PHASES: &str = "[[phases]]";
const INTERFACE: &str = "[interface]";

const INC: Option<&str> = Some("incremental");
const UV: &[&str] = &["u", "v"];
const OPENING_ONLY: Absent = Rule("required with `opening`, refused otherwise");
const XY: Ty = V("`[x, y]`");
const FLOAT: Ty = V("float");
const INTEGER: Ty = V("integer");
const BOOL: Ty = V("bool");
const STRING: Ty = V("string");

/// Every key of the case file, section by section in the order of the reference.
#[rustfmt::skip]
pub static SCHEMA: &[Entry] = &[
    // The top level.
    key(TOP, None, "title", STRING, Nothing, "", "A free title, copied to `summary.json`."),
    key(TOP, None, "material", Table(MATERIAL), Required, "", "The isotropic linear elastic law and its optional damage law."),
    key(TOP, None, "domain", Table(DOMAIN), Required, "", "The outer boundary, by `kind`, and its holes."),
    key(TOP, None, "tessellation", Table(TESSELLATION), Required, "", "How the nuclei are placed, by `kind`."),
    key(TOP, None, "kinematics", Table(KINEMATICS), Optional, "", "Which kinematics to run, and their parameters."),
    key(TOP, None, "parts", Table(PARTS), Nothing, "", "Named boundary parts selected geometrically, beside the domain's own tags."),
    key(TOP, None, "conditions", Tables(CONDITIONS), Nothing, "", "The boundary conditions (displacements, forces, tractions, pressures), applied in order."),
    key(TOP, None, "output", Table(OUTPUT), Optional, "", "Which files `rbsm run` writes (`summary.json` always)."),
    key(TOP, None, "analysis", Table(ANALYSIS), Rule("`kind = \"linear\"`"), "", "One linear elastic solve, or an incremental (cracking) analysis; a linear one is not recorded in `summary.json`."),
    key(TOP, None, "ensemble", Table(ENSEMBLE), Nothing, "", "What `rbsm ensemble` records per seed besides the CP statistics; ignored by the other commands."),
    key(TOP, None, "mesostructure", Table(MESOSTRUCTURE), Nothing, "", "Aggregates in a mortar, by `kind`: the cells follow their outlines, each cell is `mortar` or `aggregate`; absent, one material."),
    key(TOP, None, "phases", Tables(PHASES), Nothing, "", "The constants of the phases `mortar` and `aggregate` (needs `[mesostructure]`); a phase not listed takes `[material]`'s."),
    key(TOP, None, "interface", Table(INTERFACE), Nothing, "", "The interface (ITZ) law of a CP between two phases: the weaker phase's E, f_t and G_F times these factors (needs `[mesostructure]`)."),
    // [material]
    key(MATERIAL, None, "E", FLOAT, Required, "MPa", "Young's modulus E (capital `E`), within [1e-50, 1e50]."),
    key(MATERIAL, None, "nu", FLOAT, Required, "", "Poisson's ratio ν, in (−1, 0.5)."),
    key(MATERIAL, None, "hypothesis", Choice(&["plane-stress", "plane-strain"]), Required, "", "The 2D hypothesis: σzz = 0 (plane stress) or εzz = 0 (plane strain)."),
    key(MATERIAL, None, "thickness", FLOAT, Is("1"), "mm", "The thickness t, within [1e-50, 1e50]."),
    key(MATERIAL, None, "damage", Table(DAMAGE), Nothing, "", "The damage law of every contact point (cracking); it needs `[analysis] kind = \"incremental\"`. Absent, the material stays elastic."),
    // [material.damage]
    key(DAMAGE, None, "law", Choice(&["lattice-damage"]), Required, "", "The law: the isotropic lattice damage law (Grassl; OOFEM's `latticedamage`), the only one for now."),
    key(DAMAGE, None, "f_t", FLOAT, Required, "MPa", "The tensile strength f_t."),
    key(DAMAGE, None, "G_F", FLOAT, Required, "N/mm", "The fracture energy G_F (capital `G_F`)."),
    key(DAMAGE, None, "coh", FLOAT, Is("2"), "", "The shear-to-tension strength ratio."),
    key(DAMAGE, None, "ec", FLOAT, Is("10"), "", "The compression-to-tension strength ratio (> 1)."),
    key(DAMAGE, None, "softening", Choice(&["linear", "exponential"]), Is("\"exponential\""), "", "The softening branch: σ = f_t (1 − w/w_f) with w_f = 2 G_F/f_t (linear), or σ = f_t exp(−w/w_f) with w_f = G_F/f_t (exponential)."),
    // [domain]
    variant(DOMAIN, "rectangle", "An axis-aligned rectangle; boundary tags `bottom`, `right`, `top`, `left`."),
    key(DOMAIN, Some("rectangle"), "min", XY, Required, "mm", "The lower-left corner."),
    key(DOMAIN, Some("rectangle"), "max", XY, Required, "mm", "The upper-right corner."),
    key(DOMAIN, Some("rectangle"), "holes", Tables(HOLES), Nothing, "", "Holes, any number; hole k is tagged `hole<k>`."),
    variant(DOMAIN, "disc", "A disc; boundary tag `rim`."),
    key(DOMAIN, Some("disc"), "centre", XY, Required, "mm", "The centre."),
    key(DOMAIN, Some("disc"), "radius", FLOAT, Required, "mm", "The radius."),
    key(DOMAIN, Some("disc"), "holes", Tables(HOLES), Nothing, "", "Holes, any number; hole k is tagged `hole<k>`."),
    variant(DOMAIN, "polygon", "A simple polygon, either orientation; boundary tags `edge0`, `edge1`, … from its first vertex on."),
    key(DOMAIN, Some("polygon"), "vertices", V("`[[x, y], …]`"), Required, "mm", "The vertices."),
    key(DOMAIN, Some("polygon"), "holes", Tables(HOLES), Nothing, "", "Holes, any number; hole k is tagged `hole<k>`."),
    // [[domain.holes]]
    variant(HOLES, "circle", "A circular hole."),
    key(HOLES, Some("circle"), "centre", XY, Required, "mm", "The centre."),
    key(HOLES, Some("circle"), "radius", FLOAT, Required, "mm", "The radius."),
    variant(HOLES, "polygon", "A polygonal hole, either orientation; its edges are also tagged `hole<k>.edge<m>`."),
    key(HOLES, Some("polygon"), "vertices", V("`[[x, y], …]`"), Required, "mm", "The vertices."),
    variant(HOLES, "ellipse", "An elliptical hole, discretised as a polygon with vertices equally spaced in arc length, the first at the end of the first semi-axis; its edges are also tagged `hole<k>.edge<m>`."),
    key(HOLES, Some("ellipse"), "centre", XY, Required, "mm", "The centre."),
    key(HOLES, Some("ellipse"), "semi_axes", V("`[a, b]`"), Required, "mm", "The semi-axes, a along the direction `angle_deg`."),
    key(HOLES, Some("ellipse"), "angle_deg", FLOAT, Is("0"), "degrees", "The direction of the first semi-axis, counter-clockwise from x."),
    key(HOLES, Some("ellipse"), "vertices", INTEGER, Rule("round(P/s) within 8 to 20000"), "", "The number of polygon vertices, 3 to 20000; the default (P the perimeter) gives each polygon edge one boundary cell."),
    // [tessellation]
    variant(TESSELLATION, "random", "Boundary nuclei every s along the boundary, interior nuclei by random sequential addition with a minimum distance d_min; the mean cell area is s² (N ≈ area/s²)."),
    key(TESSELLATION, Some("random"), "s", FLOAT, Required, "mm", "The mean cell size s."),
    key(TESSELLATION, Some("random"), "d_min", FLOAT, Rule("0.8 s"), "mm", "The minimum distance between nuclei, at most 0.83 s."),
    key(TESSELLATION, Some("random"), "seed", INTEGER, Is("1"), "", "The seed of the random generator (ChaCha8); `rbsm ensemble` replaces it."),
    key(TESSELLATION, Some("random"), "boundary_margin", FLOAT, Nothing, "mm", "The least distance of an interior nucleus from the boundary line, in [0, s); absent (0), interior nuclei keep d_min from the boundary nuclei only."),
    key(TESSELLATION, Some("random"), "grading", Choice(&["none", "auto"]), Nothing, "", "Automatic grading: `auto` also makes the cell size h ≤ 0.5 lfs near small features (lfs: the distance to the nearest non-incident boundary feature); absent or `none`, h = s but in the `refine` regions."),
    key(TESSELLATION, Some("random"), "refine", Tables(REFINE), Nothing, "", "Regions of finer cells, each with its own s; h grows away from each with slope 0.4 up to s."),
    variant(TESSELLATION, "lattice", "The square lattice of spacing about s (a rectangle without holes only)."),
    key(TESSELLATION, Some("lattice"), "s", FLOAT, Required, "mm", "The spacing."),
    variant(TESSELLATION, "points", "The user's own nuclei, from a CSV file with columns `x_mm,y_mm` and optionally `boundary` (as `rbsm mesh` writes `nuclei.csv`); nucleus k (line k + 2) becomes cell k."),
    key(TESSELLATION, Some("points"), "file", STRING, Required, "", "The CSV file, relative to the case file's folder."),
    // [[tessellation.refine]]
    variant(REFINE, "circle", "A disc of finer cells."),
    key(REFINE, Some("circle"), "centre", XY, Required, "mm", "The centre."),
    key(REFINE, Some("circle"), "radius", FLOAT, Required, "mm", "The radius."),
    key(REFINE, Some("circle"), "s", FLOAT, Required, "mm", "The cell size inside."),
    variant(REFINE, "rectangle", "An axis-aligned rectangle of finer cells."),
    key(REFINE, Some("rectangle"), "min", XY, Required, "mm", "The lower-left corner."),
    key(REFINE, Some("rectangle"), "max", XY, Required, "mm", "The upper-right corner."),
    key(REFINE, Some("rectangle"), "s", FLOAT, Required, "mm", "The cell size inside."),
    variant(REFINE, "polygon", "A simple polygon of finer cells."),
    key(REFINE, Some("polygon"), "vertices", V("`[[x, y], …]`"), Required, "mm", "The vertices."),
    key(REFINE, Some("polygon"), "s", FLOAT, Required, "mm", "The cell size inside."),
    variant(REFINE, "band", "The band of finer cells within `width` of a boundary tag of the domain."),
    key(REFINE, Some("band"), "part", STRING, Required, "", "The domain tag (`bottom`, `hole0`, `edge2`, `hole1.edge0`, …)."),
    key(REFINE, Some("band"), "width", FLOAT, Required, "mm", "The half-width of the band, ≥ 0."),
    key(REFINE, Some("band"), "s", FLOAT, Required, "mm", "The cell size inside."),
    // [kinematics]
    key(KINEMATICS, None, "ids", V("`[string, …]`"), Is("[\"fe-rbsm\"]"), "", "The kinematics to run, in order (`rbsm list`); `--kinematics` overrides it."),
    key(KINEMATICS, None, "<id>", Table(KINEMATICS_PARAMS), Optional, "", "The parameters of the kinematics `<id>`; those left out take their defaults."),
    // [parts.<name>]
    variant(PARTS, "union", "The union of domain tags and other (non-union) parts."),
    key(PARTS, Some("union"), "of", V("`[string, …]`"), Required, "", "The tags and parts."),
    variant(PARTS, "line", "The boundary nuclei within `tol` of the infinite line through `point` along `direction`."),
    key(PARTS, Some("line"), "point", XY, Required, "mm", "A point of the line."),
    key(PARTS, Some("line"), "direction", XY, Required, "", "Its direction (need not be unit)."),
    key(PARTS, Some("line"), "tol", FLOAT, Rule("1e-9 s"), "mm", "The tolerance."),
    variant(PARTS, "segment", "The boundary nuclei within `tol` of the segment from `a` to `b`."),
    key(PARTS, Some("segment"), "a", XY, Required, "mm", "The start."),
    key(PARTS, Some("segment"), "b", XY, Required, "mm", "The end."),
    key(PARTS, Some("segment"), "tol", FLOAT, Rule("1e-9 s"), "mm", "The tolerance."),
    variant(PARTS, "circle", "The boundary nuclei within `tol` of a circle."),
    key(PARTS, Some("circle"), "centre", XY, Required, "mm", "The centre."),
    key(PARTS, Some("circle"), "radius", FLOAT, Required, "mm", "The radius."),
    key(PARTS, Some("circle"), "tol", FLOAT, Rule("1e-9 s"), "mm", "The tolerance."),
    variant(PARTS, "arc", "The nuclei of the domain tag `of` whose polar angle about `centre` lies in the arc from `from_deg` to `to_deg`, counter-clockwise."),
    key(PARTS, Some("arc"), "of", STRING, Required, "", "A domain tag (`rim`, `hole0`, …)."),
    key(PARTS, Some("arc"), "centre", XY, Rule("the centre of the circle `of`"), "mm", "The centre of the angles; needed when `of` is not a circle (`rim` of a disc or a circular `hole<k>`)."),
    key(PARTS, Some("arc"), "from_deg", FLOAT, Required, "degrees", "The start angle."),
    key(PARTS, Some("arc"), "to_deg", FLOAT, Required, "degrees", "The end angle."),
    // [[conditions]]
    variant(CONDITIONS, "displacement", "Prescribed displacement components, any of `u`, `v`, `theta`; `theta` applies only to kinematics with rotations."),
    key(CONDITIONS, Some("displacement"), "on", STRING, Nothing, "", "The part (domain tag or `[parts.<name>]`); without it, all nuclei."),
    key(CONDITIONS, Some("displacement"), "at", XY, Nothing, "mm", "Only the nucleus (of `on`) nearest this point."),
    key(CONDITIONS, Some("displacement"), "u", FLOAT, Nothing, "mm", "The displacement u along x."),
    key(CONDITIONS, Some("displacement"), "v", FLOAT, Nothing, "mm", "The displacement v along y."),
    key(CONDITIONS, Some("displacement"), "theta", FLOAT, Nothing, "rad", "The rotation θ."),
    variant(CONDITIONS, "affine", "The affine field u = a + B x at the nuclei."),
    key(CONDITIONS, Some("affine"), "on", STRING, Nothing, "", "The part; without it, all nuclei."),
    key(CONDITIONS, Some("affine"), "at", XY, Nothing, "mm", "Only the nucleus (of `on`) nearest this point."),
    key(CONDITIONS, Some("affine"), "a", V("`[ax, ay]`"), Is("[0, 0]"), "mm", "The constant part a."),
    key(CONDITIONS, Some("affine"), "B", V("`[[Bxx, Bxy], [Byx, Byy]]`"), Required, "", "The gradient B (capital `B`), row by row: u = ax + Bxx x + Bxy y, v = ay + Byx x + Byy y."),
    key(CONDITIONS, Some("affine"), "components", Choices(UV), Is("[\"u\", \"v\"]"), "", "Which components to prescribe."),
    variant(CONDITIONS, "radial", "A radial displacement u = u_r (x − c)/|x − c|."),
    key(CONDITIONS, Some("radial"), "on", STRING, Nothing, "", "The part; without it, all nuclei."),
    key(CONDITIONS, Some("radial"), "at", XY, Nothing, "mm", "Only the nucleus (of `on`) nearest this point."),
    key(CONDITIONS, Some("radial"), "centre", XY, Required, "mm", "The centre c."),
    key(CONDITIONS, Some("radial"), "u_r", FLOAT, Required, "mm", "The radial displacement, positive outwards from the centre."),
    variant(CONDITIONS, "force", "A point force on the nucleus nearest `at`."),
    key(CONDITIONS, Some("force"), "on", STRING, Nothing, "", "Restricts the search for the nearest nucleus to this part."),
    key(CONDITIONS, Some("force"), "at", XY, Required, "mm", "The point."),
    key(CONDITIONS, Some("force"), "f", V("`[Fx, Fy]`"), Required, "N", "The force."),
    variant(CONDITIONS, "traction", "A uniform traction on the boundary edges of a part, as consistent nodal forces."),
    key(CONDITIONS, Some("traction"), "on", STRING, Required, "", "The part."),
    key(CONDITIONS, Some("traction"), "t", V("`[tx, ty]`"), Required, "MPa", "The traction."),
    variant(CONDITIONS, "pressure", "A uniform pressure on the boundary edges of a part along the inward normal, as consistent nodal forces."),
    key(CONDITIONS, Some("pressure"), "on", STRING, Required, "", "The part."),
    key(CONDITIONS, Some("pressure"), "p", FLOAT, Required, "MPa", "The pressure, positive pushing into the body."),
    // [output]
    key(OUTPUT, None, "cells", BOOL, Is("true"), "", "`cells.csv`."),
    key(OUTPUT, None, "contact_points", BOOL, Is("true"), "", "`contact_points.csv`, one row per CP and kinematics (an incremental analysis writes `<id>.cps.<step>.csv` per saved step instead)."),
    key(OUTPUT, None, "triangles", BOOL, Is("true"), "", "`triangles.csv`."),
    key(OUTPUT, None, "reactions", BOOL, Is("true"), "", "`reactions.csv`."),
    key(OUTPUT, None, "vtu", BOOL, Is("false"), "", "`<id>.cells.vtu` and `<id>.cps.vtu` per kinematics (`mesh.vtu` for `rbsm mesh`; an incremental analysis: per saved step, and the collection `<id>.pvd`)."),
    key(OUTPUT, None, "svg", BOOL, Nothing, "", "`mesh.svg` for `rbsm mesh`: the cells coloured by their size √A on a logarithmic scale, over the boundary; absent, false."),
    // [analysis]
    variant(ANALYSIS, "linear", "One linear elastic solve under the case's conditions."),
    variant(ANALYSIS, "incremental", "Load steps under the `[[conditions]]` scaled by a load factor λ (at λ = 1 the case's values), with the `[material.damage]` law at every contact point if there is one (elastic otherwise)."),
    key(ANALYSIS, INC, "control", Choice(&["load-factor", "opening", "dissipation", "sequential"]), Required, "", "What grows step by step: the load factor λ; the `opening` b − a (follows snap-backs); the energy `dissipation` per step (passes every snap-back; needs a damage law); or none, `sequential`: sequentially linear, one CP damaged per event (needs a damage law)."),
    key(ANALYSIS, INC, "step", FLOAT, Rule("required, refused with `sequential`"), "λ, mm or N·mm", "The step of the controlled quantity (> 0): Δλ, mm of opening, N·mm of dissipated energy."),
    key(ANALYSIS, INC, "max_step", FLOAT, Rule("`step`"), "λ, mm or N·mm", "The largest step, at least `step` (the step grows by 1.5 after two easy steps); refused with `sequential`."),
    key(ANALYSIS, INC, "final", FLOAT, Nothing, "λ, mm or N·mm", "Stop when the controlled quantity reaches this value (> 0); with `sequential` a load factor."),
    key(ANALYSIS, INC, "stop_load_fraction", FLOAT, Rule("0.01 without `final`, none with it"), "", "Stop after the peak once the load P falls below this fraction of the peak, in (0, 1) (`sequential`: for 50 events in a row)."),
    key(ANALYSIS, INC, "max_steps", INTEGER, Is("10000"), "", "At most this many converged steps (≥ 1); with `sequential`, events."),
    key(ANALYSIS, INC, "load", STRING, Required, "", "The part whose reaction is the reported load P and whose mean displacement is the reported displacement δ."),
    key(ANALYSIS, INC, "load_component", Choice(UV), Required, "", "The component of the load part's reaction and displacement."),
    key(ANALYSIS, INC, "save_every", INTEGER, Is("10"), "", "Per-step files every this many steps (≥ 1), besides the peak and the last step."),
    key(ANALYSIS, INC, "a", XY, OPENING_ONLY, "mm", "`opening`: the nucleus nearest this point is the first end; a point farther than s outside the body is refused."),
    key(ANALYSIS, INC, "b", XY, OPENING_ONLY, "mm", "`opening`: the nucleus nearest this point is the second end; a point farther than s outside the body is refused."),
    key(ANALYSIS, INC, "component", Choice(UV), OPENING_ONLY, "", "`opening`: the displacement component whose difference b − a is controlled."),
    key(ANALYSIS, INC, "teeth_damage", INTEGER, Rule("20 with `sequential`, refused otherwise"), "", "`sequential`: the damage levels of the saw-tooth near the peak (≥ 1)."),
    key(ANALYSIS, INC, "teeth_stress", INTEGER, Rule("20 with `sequential`, refused otherwise"), "", "`sequential`: the stress levels of the saw-tooth along the softening branch (≥ 1)."),
    key(ANALYSIS, INC, "max_drop", FLOAT, Rule("1.5 with `sequential`, refused otherwise"), "", "`sequential`: the largest stiffness ratio between two teeth (> 1)."),
    key(ANALYSIS, INC, "max_update", INTEGER, Rule("240 with `sequential`, refused otherwise"), "", "`sequential`: the most free DOFs the kept factorization is updated on before the secant matrix is refactorized (0: at every event)."),
    key(ANALYSIS, INC, "delta", FLOAT, Rule("0 with `sequential`, refused otherwise"), "", "`sequential`: every CP whose critical load factor lies within (1 + δ) of the smallest enters the same event (finite, ≥ 0); 0 takes the critical CP alone."),
    key(ANALYSIS, INC, "process_zone", FLOAT, Rule("none with `sequential`, refused otherwise"), "", "`sequential`: run the events on a process zone, the CPs whose critical load factor is at most this times the event's (finite, ≥ 1), the far field checked every 50 events with a margin of 0.05 and rolled back to where it would have cracked first: the same events at a cost that grows with the zone, the displacements of the per-step files recomputed by one solve per saved step; none solves every event on the whole model."),
    key(ANALYSIS, INC, "implex", BOOL, Rule("false, refused with `sequential`"), "", "Retry a step whose Newton attempt ran out of iterations from an IMPL-EX predictor (the damage extrapolated from the last two steps)."),
    key(ANALYSIS, INC, "local_control", BOOL, Rule("false with `dissipation`, refused otherwise"), "", "`dissipation`: retry a step whose Newton attempt ran out of iterations with the equivalent strain of the CP that snaps back as its control, the load factor free."),
    // [mesostructure]
    variant(MESOSTRUCTURE, "random", "Circular aggregates of a grading curve placed by take and place, largest first, up to an area fraction (`aggregates.csv` records them)."),
    key(MESOSTRUCTURE, Some("random"), "grading", Choice(&["fuller", "sieve"]), Required, "", "Fuller's curve P(d) = (d/d_max)^q between d_min and d_max, or a sieve table."),
    key(MESOSTRUCTURE, Some("random"), "d_min", FLOAT, Nothing, "mm", "`fuller`: the smallest diameter."),
    key(MESOSTRUCTURE, Some("random"), "d_max", FLOAT, Nothing, "mm", "`fuller`: the largest diameter."),
    key(MESOSTRUCTURE, Some("random"), "exponent", FLOAT, Rule("0.5 with `fuller`"), "", "`fuller`: the exponent q."),
    key(MESOSTRUCTURE, Some("random"), "sizes", V("`[d, …]`"), Nothing, "mm", "`sieve`: the sieve sizes, increasing (the first is d_min, the last d_max)."),
    key(MESOSTRUCTURE, Some("random"), "passing", V("`[p, …]`"), Nothing, "", "`sieve`: the passing fraction of the aggregate area at each size, non-decreasing, in [0, 1]."),
    key(MESOSTRUCTURE, Some("random"), "fraction", FLOAT, Required, "", "The target aggregate area fraction, in (0, 0.7]."),
    key(MESOSTRUCTURE, Some("random"), "gap", FLOAT, Rule("0.8 s"), "mm", "The least surface-to-surface distance between two aggregates (at least 0.8 s: the outlines' nuclei need it)."),
    key(MESOSTRUCTURE, Some("random"), "cover", FLOAT, Rule("0.8 s"), "mm", "The least distance of an aggregate from the boundary (at least 0.8 s)."),
    key(MESOSTRUCTURE, Some("random"), "seed", INTEGER, Is("1"), "", "The seed of the placement (ChaCha8)."),
    variant(MESOSTRUCTURE, "file", "The aggregates of a CSV file with columns `x_mm,y_mm,d_mm` (as `rbsm mesh` and `rbsm run` write `aggregates.csv`)."),
    key(MESOSTRUCTURE, Some("file"), "file", STRING, Required, "", "The CSV file, relative to the case file's folder."),
    // [[phases]]
    key(PHASES, None, "name", STRING, Required, "", "`mortar` or `aggregate`."),
    key(PHASES, None, "E", FLOAT, Nothing, "MPa", "Young's modulus; absent, `[material] E`. Phases of different E need an incremental analysis and `spring-network` or `rbsm`."),
    key(PHASES, None, "nu", FLOAT, Nothing, "", "The phases share `[material] nu`; if given it must equal it."),
    key(PHASES, None, "f_t", FLOAT, Nothing, "MPa", "The tensile strength; absent, `[material.damage] f_t` (coh, ec and softening are always `[material.damage]`'s)."),
    key(PHASES, None, "G_F", FLOAT, Nothing, "N/mm", "The fracture energy; absent, `[material.damage] G_F`."),
    // [interface]
    key(INTERFACE, None, "E", FLOAT, Is("1"), "", "The factor on the weaker phase's E."),
    key(INTERFACE, None, "f_t", FLOAT, Is("1"), "", "The factor on the weaker phase's f_t."),
    key(INTERFACE, None, "G_F", FLOAT, Is("1"), "", "The factor on the weaker phase's G_F."),
    // [ensemble]
    key(ENSEMBLE, None, "probes", V("`[[x, y], …]`"), Nothing, "mm", "Probe points: the displacements u, v of the nucleus nearest each (`probe<k>_u_mm`, `probe<k>_v_mm`)."),
    key(ENSEMBLE, None, "boundary_distance", FLOAT, Is("2"), "s", "The interior CPs (the `interior_…` columns) are farther than this × s from the boundary."),
    key(ENSEMBLE, None, "reference", Table(REFERENCE), Nothing, "", "The analytic stress field to compare the CP stresses with (the `rms_error_…` columns), often inline: `reference = { kind = \"uniform\", … }`."),
    // [ensemble.reference]
    variant(REFERENCE, "uniform", "A uniform stress."),
    key(REFERENCE, Some("uniform"), "sigma", V("`[σxx, σyy, σxy]`"), Required, "MPa", "The stress."),
    variant(REFERENCE, "kirsch", "Kirsch's infinite plate with a circular hole under a remote stress; CPs inside the hole (next to its chords) are moved radially onto it."),
    key(REFERENCE, Some("kirsch"), "centre", XY, Required, "mm", "The hole's centre."),
    key(REFERENCE, Some("kirsch"), "radius", FLOAT, Required, "mm", "The hole's radius."),
    key(REFERENCE, Some("kirsch"), "remote", FLOAT, Required, "MPa", "The remote stress S."),
    key(REFERENCE, Some("kirsch"), "load", Choice(&["uniaxial-x", "uniaxial-y", "equal-biaxial"]), Required, "", "σxx = S, σyy = S, or σxx = σyy = S (Lamé's solution for the hole)."),
    variant(REFERENCE, "lame", "Lamé's ring a ≤ r ≤ b under the pressures p_i on r = a and p_o on r = b, positive pushing into the material."),
    key(REFERENCE, Some("lame"), "centre", XY, Required, "mm", "The centre."),
    key(REFERENCE, Some("lame"), "inner_radius", FLOAT, Required, "mm", "The inner radius a."),
    key(REFERENCE, Some("lame"), "outer_radius", FLOAT, Required, "mm", "The outer radius b."),
    key(REFERENCE, Some("lame"), "p_inner", FLOAT, Required, "MPa", "The inner pressure p_i."),
    key(REFERENCE, Some("lame"), "p_outer", FLOAT, Is("0"), "MPa", "The outer pressure p_o."),
];

/// The sections in the order of [`SCHEMA`], each with its `kind`s (empty for an untagged
/// section) in order.
pub fn sections() -> Vec<(&'static str, Vec<&'static str>)> {
    let mut out: Vec<(&'static str, Vec<&'static str>)> = Vec::new();
    for e in SCHEMA {
        let at = match out.iter().position(|(s, _)| *s == e.section) {
            Some(at) => at,
            None => {
                out.push((e.section, Vec::new()));
                out.len() - 1
            }
        };
        if let Some(kind) = e.kind
            && !out[at].1.contains(&kind)
        {
            out[at].1.push(kind);
        }
    }
    out
}

/// The entries of one section (and `kind`), without the `kind` entry itself.
pub fn keys(section: &str, kind: Option<&str>) -> impl Iterator<Item = &'static Entry> {
    SCHEMA
        .iter()
        .filter(move |e| e.section == section && e.kind == kind && e.ty != Tag)
}

/// The description of a section: the meaning of the key that opens it.
fn section_meaning(section: &str) -> &'static str {
    SCHEMA
        .iter()
        .find(|e| matches!(e.ty, Table(s) | Tables(s) if s == section))
        .map_or("", |e| e.meaning)
}

/// The description of one `kind` of a tagged section.
fn variant_meaning(section: &str, kind: &str) -> &'static str {
    SCHEMA
        .iter()
        .find(|e| e.section == section && e.kind == Some(kind) && e.ty == Tag)
        .map_or("", |e| e.meaning)
}

/// The two renderings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Style {
    Text,
    Markdown,
}

impl Style {
    /// A piece of code (a key, a value).
    fn code(self, s: &str) -> String {
        match self {
            Style::Text => s.to_owned(),
            Style::Markdown => format!("`{s}`"),
        }
    }

    /// A table cell: pipes escaped in Markdown.
    fn cell(self, s: &str) -> String {
        match self {
            Style::Text => s.to_owned(),
            Style::Markdown => s.replace('|', "\\|"),
        }
    }

    /// A section's heading.
    fn heading(self, level: usize, title: &str) -> String {
        match self {
            Style::Text => format!("{title}\n"),
            Style::Markdown => format!("{} {title}\n\n", "#".repeat(level)),
        }
    }

    /// A paragraph.
    fn paragraph(self, text: &str) -> String {
        match self {
            Style::Text => format!("  {text}\n"),
            Style::Markdown => format!("{text}\n\n"),
        }
    }
}

/// A table's rows: key, type, default, unit, meaning.
type Row = [String; 5];

fn ty_text(ty: Ty, style: Style) -> String {
    let quoted = |v: &[&str]| {
        v.iter()
            .map(|c| style.code(&format!("\"{c}\"")))
            .collect::<Vec<_>>()
            .join(" | ")
    };
    match ty {
        V(t) => match style {
            Style::Text => t.replace('`', ""),
            Style::Markdown => t.to_owned(),
        },
        Choice(v) => quoted(v),
        Choices(v) => format!("list of {}", quoted(v)),
        Tag => "string".to_owned(),
        Table(s) => format!("table {}", style.code(s)),
        Tables(s) => format!("array of tables {}", style.code(s)),
    }
}

fn absent_text(absent: Absent, style: Style) -> String {
    match absent {
        Required => "required".to_owned(),
        Is(v) => style.code(v),
        Nothing => "none".to_owned(),
        Optional => "optional".to_owned(),
        Rule(t) => match style {
            Style::Text => t.replace('`', ""),
            Style::Markdown => t.to_owned(),
        },
    }
}

fn plain(text: &str, style: Style) -> String {
    match style {
        Style::Text => text.replace('`', ""),
        Style::Markdown => text.to_owned(),
    }
}

fn row(e: &Entry, style: Style) -> Row {
    [
        style.code(e.key),
        ty_text(e.ty, style),
        absent_text(e.absent, style),
        e.unit.to_owned(),
        plain(e.meaning, style),
    ]
}

/// A table of rows: Markdown's pipes, or columns aligned with two spaces.
fn table(rows: &[Row], style: Style) -> String {
    const HEAD: [&str; 5] = ["key", "type", "default", "unit", "meaning"];
    let mut s = String::new();
    match style {
        Style::Markdown => {
            s.push_str("| key | type | default | unit | meaning |\n|---|---|---|---|---|\n");
            for r in rows {
                let cells: Vec<String> = r.iter().map(|c| style.cell(c)).collect();
                let _ = writeln!(s, "| {} |", cells.join(" | "));
            }
            s.push('\n');
        }
        Style::Text => {
            let mut width = HEAD.map(|h| h.chars().count());
            for r in rows {
                for (w, c) in width.iter_mut().zip(r) {
                    *w = (*w).max(c.chars().count());
                }
            }
            let line = |cells: [&str; 5]| {
                let mut l = String::from("   ");
                for (k, c) in cells.iter().enumerate() {
                    l.push(' ');
                    l.push_str(c);
                    if k < 4 {
                        l.push_str(&" ".repeat(width[k] - c.chars().count() + 1));
                    }
                }
                l.trim_end().to_owned() + "\n"
            };
            s.push_str(&line(HEAD));
            for r in rows {
                s.push_str(&line(
                    [&r[0], &r[1], &r[2], &r[3], &r[4]].map(String::as_str),
                ));
            }
            s.push('\n');
        }
    }
    s
}

/// The section's title: `[material]`, `[domain] kind = "rectangle"`, `Top level`.
fn title(section: &str, kind: Option<&str>, style: Style) -> String {
    let name = if section.is_empty() {
        "Top level".to_owned()
    } else {
        style.code(section)
    };
    match kind {
        Some(k) => format!("{name} kind = {}", style.code(&format!("\"{k}\""))),
        None => name,
    }
}

/// The parameters of each registered kinematics, `[kinematics.<id>]`.
fn kinematics_params(style: Style) -> String {
    let mut s = String::new();
    push_heading(&mut s, style, 3, &style.code(KINEMATICS_PARAMS));
    s.push_str(&style.paragraph(&plain(
        "The parameters of one kinematics (`rbsm list` shows them too), e.g. `[kinematics.rbsm] kth_factor = 1.0`; an unknown parameter or a value outside its range is an error.",
        style,
    )));
    let registry = rbsm_kinematics::registry();
    let none: Vec<String> = registry
        .iter()
        .filter(|e| e.params.is_empty())
        .map(|e| style.code(e.id))
        .collect();
    if !none.is_empty() {
        s.push_str(&style.paragraph(&format!("No parameters: {}.", none.join(", "))));
    }
    for e in registry.iter().filter(|e| !e.params.is_empty()) {
        push_heading(
            &mut s,
            style,
            4,
            &style.code(&format!("[kinematics.{}]", e.id)),
        );
        s.push_str(&style.paragraph(&format!("{}.", e.summary)));
        let rows: Vec<Row> = e
            .params
            .iter()
            .map(|p| {
                [
                    style.code(p.name),
                    format!("float in [{}, {}]", p.range.0, p.range.1),
                    style.code(&p.default.to_string()),
                    String::new(),
                    format!("{}.", p.doc),
                ]
            })
            .collect();
        s.push_str(&table(&rows, style));
    }
    s
}

/// Appends a heading, after a blank line in plain text.
fn push_heading(s: &mut String, style: Style, level: usize, title: &str) {
    if style == Style::Text && !s.is_empty() && !s.ends_with("\n\n") {
        s.push('\n');
    }
    s.push_str(&style.heading(level, title));
}

fn render(style: Style) -> String {
    let mut s = String::new();
    let intro = plain(
        "Defaults: `required` keys must be given; `none` means the key is simply absent; `optional` tables may be left out, their keys taking their defaults. Units N, mm, MPa; angles in degrees.",
        style,
    );
    match style {
        Style::Text => s.push_str(&format!("{intro}\n")),
        Style::Markdown => s.push_str(&style.paragraph(&intro)),
    }
    for (section, kinds) in sections() {
        push_heading(&mut s, style, 3, &title(section, None, style));
        let meaning = section_meaning(section);
        if !meaning.is_empty() {
            s.push_str(&style.paragraph(&plain(meaning, style)));
        }
        if kinds.is_empty() {
            let rows: Vec<Row> = keys(section, None).map(|e| row(e, style)).collect();
            s.push_str(&table(&rows, style));
        } else {
            let list: Vec<String> = kinds
                .iter()
                .map(|k| style.code(&format!("\"{k}\"")))
                .collect();
            s.push_str(&style.paragraph(&format!(
                "{} is one of {}.",
                style.code("kind"),
                list.join(", ")
            )));
            for kind in kinds {
                push_heading(&mut s, style, 4, &title(section, Some(kind), style));
                s.push_str(&style.paragraph(&plain(variant_meaning(section, kind), style)));
                let rows: Vec<Row> = keys(section, Some(kind)).map(|e| row(e, style)).collect();
                if rows.is_empty() {
                    s.push_str(&style.paragraph("No other keys."));
                } else {
                    s.push_str(&table(&rows, style));
                }
            }
        }
        if section == KINEMATICS {
            s.push_str(&kinematics_params(style));
        }
    }
    // One final newline.
    let end = s.trim_end().len();
    s.truncate(end);
    s.push('\n');
    s
}

/// `rbsm schema`: the reference as plain text, aligned columns.
pub fn text() -> String {
    render(Style::Text)
}

/// `rbsm schema --markdown`: the reference as Markdown, one table per section and `kind`
/// (key | type | default | unit | meaning); the generated block of `docs/src/case-file.md`.
pub fn markdown() -> String {
    render(Style::Markdown)
}

#[cfg(test)]
mod tests {
    //! The schema against the parser: keys, kinds, choices, required keys and defaults.

    use std::collections::BTreeSet;

    use toml::{Table as Doc, Value};

    use super::*;
    use crate::case::{
        Case, DEFAULT_STOP_LOAD_FRACTION, HoleSpec, KinematicsSpec, MAX_ELLIPSE_VERTICES, PartSpec,
        SELECTOR_TOLERANCE, TessellationSpec, ellipse_perimeter,
    };

    const MATERIAL_T: &str = "[material]\nE = 30000.0\nnu = 0.2\nhypothesis = \"plane-stress\"\n";
    const RECTANGLE: &str =
        "[domain]\nkind = \"rectangle\"\nmin = [0.0, 0.0]\nmax = [10.0, 10.0]\n";
    const DISC: &str = "[domain]\nkind = \"disc\"\ncentre = [1.0, 2.0]\nradius = 5.0\n";
    const RANDOM: &str = "[tessellation]\nkind = \"random\"\ns = 2.0\n";
    const DAMAGE_T: &str = "[material.damage]\nlaw = \"lattice-damage\"\nf_t = 3.0\nG_F = 0.1\n";
    const LOAD_FACTOR: &str = "[analysis]\nkind = \"incremental\"\ncontrol = \"load-factor\"\nstep = 0.01\nload = \"top\"\nload_component = \"v\"\n";

    fn case(domain: &str, tessellation: &str, extra: &str) -> String {
        format!("{MATERIAL_T}\n{domain}\n{tessellation}\n{extra}")
    }

    const POLYGON: &str =
        "[domain]\nkind = \"polygon\"\nvertices = [[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]]\n";
    const LATTICE: &str = "[tessellation]\nkind = \"lattice\"\ns = 2.0\n";
    const POINTS: &str = "[tessellation]\nkind = \"points\"\nfile = \"nuclei.csv\"\n";
    const MESO_T: &str = "[mesostructure]\nkind = \"random\"\ngrading = \"fuller\"\nd_min = 2.0\nd_max = 3.0\nfraction = 0.1\n";

    /// A minimal case: section, kind, domain, tessellation and the other tables.
    type Minimal = (
        &'static str,
        Option<&'static str>,
        &'static str,
        &'static str,
        &'static [&'static str],
    );

    /// The minimal cases.
    #[rustfmt::skip]
    const MINIMAL: &[Minimal] = &[
        (TOP, None, RECTANGLE, RANDOM, &[]),
        (MATERIAL, None, RECTANGLE, RANDOM, &[]),
        (DAMAGE, None, RECTANGLE, RANDOM, &[DAMAGE_T, LOAD_FACTOR]),
        (DOMAIN, Some("rectangle"), RECTANGLE, RANDOM, &[]),
        (DOMAIN, Some("disc"), DISC, RANDOM, &[]),
        (DOMAIN, Some("polygon"), POLYGON, RANDOM, &[]),
        (HOLES, Some("circle"), RECTANGLE, RANDOM, &["[[domain.holes]]\nkind = \"circle\"\ncentre = [5.0, 5.0]\nradius = 1.0\n"]),
        (HOLES, Some("polygon"), RECTANGLE, RANDOM, &["[[domain.holes]]\nkind = \"polygon\"\nvertices = [[4.0, 4.0], [6.0, 4.0], [5.0, 6.0]]\n"]),
        (HOLES, Some("ellipse"), RECTANGLE, RANDOM, &["[[domain.holes]]\nkind = \"ellipse\"\ncentre = [5.0, 5.0]\nsemi_axes = [3.0, 1.0]\n"]),
        (TESSELLATION, Some("random"), RECTANGLE, RANDOM, &[]),
        (TESSELLATION, Some("lattice"), RECTANGLE, LATTICE, &[]),
        (TESSELLATION, Some("points"), RECTANGLE, POINTS, &[]),
        (REFINE, Some("circle"), RECTANGLE, RANDOM, &["[[tessellation.refine]]\nkind = \"circle\"\ncentre = [5.0, 5.0]\nradius = 2.0\ns = 1.0\n"]),
        (REFINE, Some("rectangle"), RECTANGLE, RANDOM, &["[[tessellation.refine]]\nkind = \"rectangle\"\nmin = [1.0, 1.0]\nmax = [4.0, 3.0]\ns = 1.0\n"]),
        (REFINE, Some("polygon"), RECTANGLE, RANDOM, &["[[tessellation.refine]]\nkind = \"polygon\"\nvertices = [[1.0, 1.0], [4.0, 1.0], [2.0, 4.0]]\ns = 1.0\n"]),
        (REFINE, Some("band"), RECTANGLE, RANDOM, &["[[tessellation.refine]]\nkind = \"band\"\npart = \"bottom\"\nwidth = 1.0\ns = 1.0\n"]),
        (KINEMATICS, None, RECTANGLE, RANDOM, &[]),
        (PARTS, Some("union"), RECTANGLE, RANDOM, &["[parts.p]\nkind = \"union\"\nof = [\"left\", \"top\"]\n"]),
        (PARTS, Some("line"), RECTANGLE, RANDOM, &["[parts.p]\nkind = \"line\"\npoint = [0.0, 0.0]\ndirection = [0.0, 1.0]\n"]),
        (PARTS, Some("segment"), RECTANGLE, RANDOM, &["[parts.p]\nkind = \"segment\"\na = [0.0, 0.0]\nb = [0.0, 5.0]\n"]),
        (PARTS, Some("circle"), RECTANGLE, RANDOM, &["[parts.p]\nkind = \"circle\"\ncentre = [5.0, 5.0]\nradius = 1.0\n"]),
        (PARTS, Some("arc"), DISC, RANDOM, &["[parts.p]\nkind = \"arc\"\nof = \"rim\"\nfrom_deg = 0.0\nto_deg = 90.0\n"]),
        (CONDITIONS, Some("displacement"), RECTANGLE, RANDOM, &["[[conditions]]\nkind = \"displacement\"\non = \"left\"\nu = 0.0\n"]),
        (CONDITIONS, Some("affine"), RECTANGLE, RANDOM, &["[[conditions]]\nkind = \"affine\"\nB = [[0.001, 0.0], [0.0, 0.0]]\n"]),
        (CONDITIONS, Some("radial"), RECTANGLE, RANDOM, &["[[conditions]]\nkind = \"radial\"\ncentre = [5.0, 5.0]\nu_r = 0.1\n"]),
        (CONDITIONS, Some("force"), RECTANGLE, RANDOM, &["[[conditions]]\nkind = \"force\"\nat = [10.0, 5.0]\nf = [1.0, 0.0]\n"]),
        (CONDITIONS, Some("traction"), RECTANGLE, RANDOM, &["[[conditions]]\nkind = \"traction\"\non = \"right\"\nt = [1.0, 0.0]\n"]),
        (CONDITIONS, Some("pressure"), RECTANGLE, RANDOM, &["[[conditions]]\nkind = \"pressure\"\non = \"right\"\np = 1.0\n"]),
        (OUTPUT, None, RECTANGLE, RANDOM, &[]),
        (ANALYSIS, Some("linear"), RECTANGLE, RANDOM, &["[analysis]\nkind = \"linear\"\n"]),
        (ANALYSIS, Some("incremental"), RECTANGLE, RANDOM, &[LOAD_FACTOR]),
        (ENSEMBLE, None, RECTANGLE, RANDOM, &["[ensemble]\nprobes = [[1.0, 1.0]]\n"]),
        (MESOSTRUCTURE, Some("random"), RECTANGLE, RANDOM, &[MESO_T]),
        (MESOSTRUCTURE, Some("file"), RECTANGLE, RANDOM, &["[mesostructure]\nkind = \"file\"\nfile = \"aggregates.csv\"\n"]),
        (PHASES, None, RECTANGLE, RANDOM, &[MESO_T, "[[phases]]\nname = \"aggregate\"\n"]),
        (INTERFACE, None, RECTANGLE, RANDOM, &[MESO_T, "[interface]\nf_t = 0.5\n"]),
        (REFERENCE, Some("uniform"), RECTANGLE, RANDOM, &["[ensemble.reference]\nkind = \"uniform\"\nsigma = [0.0, 1.0, 0.0]\n"]),
        (REFERENCE, Some("kirsch"), RECTANGLE, RANDOM, &["[ensemble.reference]\nkind = \"kirsch\"\ncentre = [5.0, 5.0]\nradius = 1.0\nremote = 1.0\nload = \"uniaxial-x\"\n"]),
        (REFERENCE, Some("lame"), RECTANGLE, RANDOM, &["[ensemble.reference]\nkind = \"lame\"\ncentre = [5.0, 5.0]\ninner_radius = 1.0\nouter_radius = 4.0\np_inner = 1.0\n"]),
    ];

    /// A minimal valid case holding the section (of that `kind`): it parses, and resolves but
    /// for `points` (whose file is not read here).
    fn minimal(section: &str, kind: Option<&str>) -> Option<String> {
        MINIMAL
            .iter()
            .find(|(s, k, ..)| *s == section && *k == kind)
            .map(|(_, _, domain, tessellation, extra)| {
                case(domain, tessellation, &extra.join("\n"))
            })
    }

    /// Every (section, kind) of the schema: `None` for an untagged section.
    fn variants() -> Vec<(&'static str, Option<&'static str>)> {
        sections()
            .into_iter()
            .flat_map(|(section, kinds)| {
                if kinds.is_empty() {
                    vec![(section, None)]
                } else {
                    kinds.into_iter().map(|k| (section, Some(k))).collect()
                }
            })
            .collect()
    }

    /// The minimal case of a section as a TOML document.
    fn doc(section: &str, kind: Option<&str>) -> Doc {
        let text = minimal(section, kind)
            .unwrap_or_else(|| panic!("no minimal case for {section} {kind:?}: add one"));
        toml::from_str(&text).unwrap_or_else(|e| panic!("{section} {kind:?}: {e}"))
    }

    /// The table of `section` in a document, created if missing: the first element of an
    /// array of tables, the only entry of a `<name>`d table.
    fn table_mut<'a>(root: &'a mut Doc, section: &str) -> &'a mut Doc {
        let path = section.trim_start_matches('[').trim_end_matches(']');
        let mut t = root;
        for seg in path.split('.').filter(|s| !s.is_empty()) {
            let next = if seg.starts_with('<') {
                let name = t.keys().next().expect("a named table").clone();
                t.get_mut(&name).expect("the named table")
            } else {
                t.entry(seg).or_insert_with(|| Value::Table(Doc::new()))
            };
            t = match next {
                Value::Table(x) => x,
                Value::Array(a) => a[0].as_table_mut().expect("an array of tables"),
                other => panic!("`{seg}` of {section} is not a table: {other}"),
            };
        }
        t
    }

    /// Parses a document as a case file: the case, or the error's message.
    fn parse(root: &Doc) -> Result<Case, String> {
        Case::from_toml(&toml::to_string(root).unwrap(), "t.toml").map_err(|e| e.to_string())
    }

    /// Parses and resolves a case file's text.
    fn resolve(text: &str) -> Result<Case, String> {
        Case::from_toml(text, "t.toml")
            .and_then(|c| c.resolved(None))
            .map_err(|e| e.to_string())
    }

    /// The names serde lists after "unknown field `zzz`" (`what` = "field") or "unknown
    /// variant `zzz`" ("variant"): "expected one of `a`, `b`", "expected `a` or `b`", "there
    /// are no fields".
    fn expected(message: &str, what: &str) -> BTreeSet<String> {
        let start = format!("unknown {what} `zzz`");
        let at = message
            .find(&start)
            .unwrap_or_else(|| panic!("no `{start}` in: {message}"));
        let rest = message[at + start.len()..].lines().next().unwrap_or("");
        rest.split('`')
            .skip(1)
            .step_by(2)
            .map(str::to_owned)
            .collect()
    }

    /// Both differences of two sets, for a message.
    fn differ(parser: &BTreeSet<String>, schema: &BTreeSet<String>) -> String {
        format!(
            "the parser's but not the schema's: {:?}; the schema's but not the parser's: {:?}",
            parser.difference(schema).collect::<Vec<_>>(),
            schema.difference(parser).collect::<Vec<_>>()
        )
    }

    fn set(names: impl IntoIterator<Item = &'static str>) -> BTreeSet<String> {
        names.into_iter().map(str::to_owned).collect()
    }

    /// Integers and floats compared by value, arrays element by element.
    fn same(a: &Value, b: &Value) -> bool {
        match (a, b) {
            (Value::Integer(x), Value::Float(y)) | (Value::Float(y), Value::Integer(x)) => {
                *x as f64 == *y
            }
            (Value::Array(x), Value::Array(y)) => {
                x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same(p, q))
            }
            _ => a == b,
        }
    }

    #[test]
    fn every_section_has_a_minimal_case_and_every_table_key_a_section() {
        let names: Vec<&str> = sections().into_iter().map(|(s, _)| s).collect();
        for (section, kind) in variants() {
            let text = minimal(section, kind)
                .unwrap_or_else(|| panic!("no minimal case for {section} {kind:?}: add one"));
            let case = Case::from_toml(&text, "t.toml")
                .unwrap_or_else(|e| panic!("{section} {kind:?}: {e}"));
            // A points or aggregates file is not read here.
            if !matches!(case.tessellation, TessellationSpec::Points { .. })
                && !matches!(
                    case.mesostructure,
                    Some(crate::case::MesostructureSpec::File { .. })
                )
            {
                case.resolved(None)
                    .unwrap_or_else(|e| panic!("{section} {kind:?}: {e}"));
            }
        }
        for e in SCHEMA {
            if let Table(s) | Tables(s) = e.ty {
                assert!(
                    s == KINEMATICS_PARAMS || names.contains(&s),
                    "`{}` of {} opens {s}, which has no section",
                    e.key,
                    e.section
                );
            }
            // A tagged section's keys all belong to a kind, which has its `kind` entry.
            let (_, kinds) = sections()
                .into_iter()
                .find(|(s, _)| *s == e.section)
                .unwrap();
            assert_eq!(e.kind.is_some(), !kinds.is_empty(), "{e:?}");
            if let Some(k) = e.kind {
                assert!(
                    !variant_meaning(e.section, k).is_empty(),
                    "{e:?}: no `kind` entry"
                );
            }
        }
        for section in &names[1..] {
            assert!(
                !section_meaning(section).is_empty(),
                "no key opens {section}"
            );
        }
        for (section, kind) in variants() {
            let all: Vec<&str> = keys(section, kind).map(|e| e.key).collect();
            let unique: BTreeSet<&str> = all.iter().copied().collect();
            assert_eq!(all.len(), unique.len(), "{section} {kind:?} repeats a key");
        }
    }

    #[test]
    fn the_keys_of_every_section_and_kind_are_the_ones_the_parser_accepts() {
        for (section, kind) in variants() {
            if section == KINEMATICS {
                // Flattened parameter tables: any key is a kinematics (see the test below).
                continue;
            }
            let mut root = doc(section, kind);
            table_mut(&mut root, section).insert("zzz".into(), Value::Integer(1));
            let message = parse(&root).expect_err("an unknown key is refused");
            let parser = expected(&message, "field");
            let schema: BTreeSet<String> = keys(section, kind).map(|e| e.key.to_owned()).collect();
            assert!(
                parser == schema,
                "{section} {kind:?}: {}",
                differ(&parser, &schema)
            );
        }
    }

    #[test]
    fn the_kinds_and_choices_are_the_ones_the_parser_knows() {
        for (section, kinds) in sections() {
            let Some(first) = kinds.first() else { continue };
            let mut root = doc(section, Some(first));
            table_mut(&mut root, section).insert("kind".into(), Value::String("zzz".into()));
            let message = parse(&root).expect_err("an unknown kind is refused");
            let parser = expected(&message, "variant");
            let schema = set(kinds.iter().copied());
            assert!(
                parser == schema,
                "{section} kinds: {}",
                differ(&parser, &schema)
            );
        }
        for e in SCHEMA {
            let (choices, value) = match e.ty {
                Choice(v) => (v, Value::String("zzz".into())),
                Choices(v) => (v, Value::Array(vec![Value::String("zzz".into())])),
                _ => continue,
            };
            let mut root = doc(e.section, e.kind);
            table_mut(&mut root, e.section).insert(e.key.into(), value);
            let message = parse(&root).expect_err("an unknown choice is refused");
            let parser = expected(&message, "variant");
            let schema = set(choices.iter().copied());
            assert!(
                parser == schema,
                "{} {:?} `{}`: {}",
                e.section,
                e.kind,
                e.key,
                differ(&parser, &schema)
            );
        }
    }

    #[test]
    fn a_required_key_is_missing_without_it() {
        for e in SCHEMA.iter().filter(|e| e.absent == Required) {
            let mut root = doc(e.section, e.kind);
            let had = table_mut(&mut root, e.section).remove(e.key);
            assert!(
                had.is_some(),
                "the minimal case of {} {:?} lacks `{}`",
                e.section,
                e.kind,
                e.key
            );
            let message = parse(&root).expect_err("a missing key is refused");
            assert!(
                message.contains(&format!("missing field `{}`", e.key)),
                "{} {:?} `{}`: {message}",
                e.section,
                e.kind,
                e.key
            );
        }
    }

    #[test]
    fn a_key_left_out_resolves_to_its_default() {
        for e in SCHEMA {
            if !matches!(e.absent, Is(_) | Nothing | Optional) || e.key.starts_with('<') {
                continue;
            }
            let what = format!("{} {:?} `{}`", e.section, e.kind, e.key);
            let mut root = doc(e.section, e.kind);
            table_mut(&mut root, e.section).remove(e.key);
            let case = parse(&root).unwrap_or_else(|m| panic!("{what}: {m}"));
            let resolved = case
                .resolved(None)
                .unwrap_or_else(|m| panic!("{what}: {m}"));
            let Value::Table(mut back) = Value::try_from(&resolved).unwrap() else {
                panic!("{what}: the case is not a table")
            };
            let got = table_mut(&mut back, e.section).get(e.key).cloned();
            match e.absent {
                Is(literal) => {
                    let want: Doc = toml::from_str(&format!("v = {literal}")).unwrap();
                    let got = got.unwrap_or_else(|| panic!("{what}: not filled in"));
                    assert!(same(&got, &want["v"]), "{what}: {got} instead of {literal}");
                }
                Nothing => assert!(
                    match &got {
                        None => true,
                        Some(Value::Array(a)) => a.is_empty(),
                        Some(Value::Table(t)) => t.is_empty(),
                        Some(_) => false,
                    },
                    "{what}: absent, but resolved to {got:?}"
                ),
                _ => {}
            }
        }
    }

    /// The rules of [`Absent::Rule`], one by one: the value the resolved case (or the solver's
    /// defaults) takes, and the numbers in the rule's text.
    #[test]
    fn every_rule_is_checked_explicitly() {
        let s = 2.0;
        let text_of = |section: &str, kind: Option<&str>| minimal(section, kind).unwrap();
        let incremental = |replace: &str, by: &str| {
            case(
                RECTANGLE,
                RANDOM,
                &format!("{DAMAGE_T}\n{}", LOAD_FACTOR.replace(replace, by)),
            )
        };
        let opening = "control = \"opening\"\na = [5.0, 0.0]\nb = [5.0, 10.0]\ncomponent = \"v\"";
        let sequential = "control = \"sequential\"";
        for e in SCHEMA {
            let Rule(rule) = e.absent else { continue };
            let what = format!("{} {:?} `{}`: {rule}", e.section, e.kind, e.key);
            match (e.section, e.kind, e.key) {
                (TOP, None, "analysis") => {
                    assert!(resolve(&text_of(TOP, None)).unwrap().analysis.is_linear());
                    assert_eq!(rule, "`kind = \"linear\"`");
                }
                (TESSELLATION, Some("random"), "d_min") => {
                    let r = resolve(&text_of(TESSELLATION, Some("random"))).unwrap();
                    let TessellationSpec::Random { d_min: Some(d), .. } = r.tessellation else {
                        panic!("{what}: not filled in")
                    };
                    assert!((d - 0.8 * s).abs() < 1e-12, "{what}: {d}");
                    assert_eq!(rule, "0.8 s");
                }
                (MESOSTRUCTURE, Some("random"), key @ ("gap" | "cover")) => {
                    let r = resolve(&text_of(MESOSTRUCTURE, Some("random"))).unwrap();
                    let Some(crate::case::MesostructureSpec::Random { gap, cover, .. }) =
                        r.mesostructure
                    else {
                        panic!("{what}: not a random mesostructure")
                    };
                    let v = if key == "gap" { gap } else { cover };
                    assert_eq!(v, Some(0.8 * s), "{what}");
                    assert_eq!(rule, "0.8 s");
                }
                (MESOSTRUCTURE, Some("random"), "exponent") => {
                    let r = resolve(&text_of(MESOSTRUCTURE, Some("random"))).unwrap();
                    let Some(crate::case::MesostructureSpec::Random { exponent, .. }) =
                        r.mesostructure
                    else {
                        panic!("{what}: not a random mesostructure")
                    };
                    assert_eq!(exponent, Some(0.5), "{what}");
                    assert!(rule.starts_with("0.5"), "{what}");
                }
                (HOLES, Some("ellipse"), "vertices") => {
                    for (axes, want) in [("[3.0, 1.0]", None), ("[30.0, 10.0]", Some(67))] {
                        let text = text_of(HOLES, Some("ellipse")).replace("[3.0, 1.0]", axes);
                        let r = resolve(&text).unwrap();
                        let HoleSpec::Ellipse {
                            semi_axes,
                            vertices: Some(n),
                            ..
                        } = r.domain.holes()[0]
                        else {
                            panic!("{what}: not filled in")
                        };
                        let p = ellipse_perimeter(semi_axes[0], semi_axes[1]);
                        let rounded = ((p / s).round() as usize).clamp(8, MAX_ELLIPSE_VERTICES);
                        assert_eq!(n, rounded, "{what}");
                        assert_eq!(n, want.unwrap_or(8), "{what}");
                    }
                    assert!(
                        rule.contains(&format!("8 to {MAX_ELLIPSE_VERTICES}")),
                        "{what}"
                    );
                }
                (PARTS, Some(kind @ ("line" | "segment" | "circle")), "tol") => {
                    let r = resolve(&text_of(PARTS, Some(kind))).unwrap();
                    let (PartSpec::Line { tol, .. }
                    | PartSpec::Segment { tol, .. }
                    | PartSpec::Circle { tol, .. }) = r.parts["p"]
                    else {
                        panic!("{what}: not a line, segment or circle")
                    };
                    assert_eq!(tol, Some(SELECTOR_TOLERANCE * s), "{what}");
                    assert_eq!(rule, format!("{SELECTOR_TOLERANCE:e} s"));
                }
                (PARTS, Some("arc"), "centre") => {
                    let r = resolve(&text_of(PARTS, Some("arc"))).unwrap();
                    let PartSpec::Arc { centre, .. } = r.parts["p"] else {
                        panic!("{what}: not an arc")
                    };
                    assert_eq!(centre, Some([1.0, 2.0]), "{what}: the disc's centre");
                    let not_a_circle = case(
                        RECTANGLE,
                        RANDOM,
                        "[parts.p]\nkind = \"arc\"\nof = \"left\"\nfrom_deg = 0.0\nto_deg = 90.0\n",
                    );
                    let m = resolve(&not_a_circle).unwrap_err();
                    assert!(m.contains("give `centre = [x, y]`"), "{what}: {m}");
                }
                (ANALYSIS, INC, key @ ("a" | "b" | "component")) => {
                    assert!(resolve(&incremental("control = \"load-factor\"", opening)).is_ok());
                    let line = opening.lines().find(|l| l.starts_with(key)).unwrap();
                    let without = opening.replace(&format!("\n{line}"), "");
                    let m =
                        resolve(&incremental("control = \"load-factor\"", &without)).unwrap_err();
                    assert!(m.contains(&format!("`{key}` is missing")), "{what}: {m}");
                    let m = resolve(&incremental("step = 0.01", &format!("step = 0.01\n{line}")))
                        .unwrap_err();
                    assert!(
                        m.contains("belongs to control = \"opening\""),
                        "{what}: {m}"
                    );
                    assert_eq!(e.absent, OPENING_ONLY);
                }
                (ANALYSIS, INC, "step") => {
                    let m = resolve(&incremental("step = 0.01\n", "")).unwrap_err();
                    assert!(m.contains("needs `step`"), "{what}: {m}");
                    let seq = incremental("control = \"load-factor\"", sequential);
                    assert!(
                        resolve(&seq).unwrap_err().contains("has no steps"),
                        "{what}"
                    );
                    assert!(resolve(&seq.replace("step = 0.01\n", "")).is_ok(), "{what}");
                    assert!(rule.contains("`sequential`"), "{what}");
                }
                (ANALYSIS, INC, "max_step") => {
                    let r = resolve(&text_of(ANALYSIS, INC)).unwrap();
                    assert_eq!(
                        r.analysis.incremental().unwrap().max_step,
                        Some(0.01),
                        "{what}"
                    );
                    assert_eq!(rule, "`step`");
                }
                (ANALYSIS, INC, "stop_load_fraction") => {
                    let r = resolve(&text_of(ANALYSIS, INC)).unwrap();
                    let f = r.analysis.incremental().unwrap().stop_load_fraction;
                    assert_eq!(f, Some(DEFAULT_STOP_LOAD_FRACTION), "{what}");
                    let r =
                        resolve(&incremental("step = 0.01", "step = 0.01\nfinal = 0.1")).unwrap();
                    assert_eq!(r.analysis.incremental().unwrap().stop_load_fraction, None);
                    assert!(
                        rule.starts_with(&format!("{DEFAULT_STOP_LOAD_FRACTION} ")),
                        "{what}"
                    );
                }
                (
                    ANALYSIS,
                    INC,
                    key @ ("teeth_damage" | "teeth_stress" | "max_drop" | "max_update" | "delta"
                    | "process_zone"),
                ) => {
                    let d = rbsm_cracking::sequential::SequentialOptions::default();
                    let value = match key {
                        "teeth_damage" => d.teeth_damage.to_string(),
                        "teeth_stress" => d.teeth_stress.to_string(),
                        "max_drop" => d.max_drop.to_string(),
                        "delta" => d.delta.to_string(),
                        "process_zone" => {
                            assert_eq!(d.condense, None, "{what}");
                            "none".to_owned()
                        }
                        _ => d.max_update.to_string(),
                    };
                    assert!(
                        rule.starts_with(&format!("{value} with `sequential`")),
                        "{what}: the solver's default is {value}"
                    );
                    let seq = incremental("control = \"load-factor\"\nstep = 0.01", sequential);
                    assert!(resolve(&format!("{seq}{key} = 2\n")).is_ok(), "{what}");
                    let m = resolve(&format!("{}{key} = 2\n", text_of(ANALYSIS, INC))).unwrap_err();
                    assert!(
                        m.contains("belongs to control = \"sequential\""),
                        "{what}: {m}"
                    );
                }
                (ANALYSIS, INC, key @ ("implex" | "local_control")) => {
                    let d = rbsm_cracking::incremental::IncrementalOptions::new(
                        rbsm_cracking::incremental::Control::LoadFactor,
                        0.01,
                    );
                    let default = if key == "implex" {
                        d.implex
                    } else {
                        d.local_control
                    };
                    assert!(rule.starts_with(&format!("{default}")), "{what}");
                    let dissipation = incremental("load-factor", "dissipation");
                    assert!(
                        resolve(&format!("{dissipation}{key} = true\n")).is_ok(),
                        "{what}"
                    );
                    let seq = incremental("control = \"load-factor\"\nstep = 0.01", sequential);
                    let m = resolve(&format!("{seq}{key} = true\n")).unwrap_err();
                    assert!(
                        m.contains(&format!("`{key}` retries a Newton step")),
                        "{what}: {m}"
                    );
                    let load_factor = resolve(&format!("{}{key} = true\n", text_of(ANALYSIS, INC)));
                    if key == "implex" {
                        assert!(load_factor.is_ok(), "{what}");
                    } else {
                        let m = load_factor.unwrap_err();
                        assert!(
                            m.contains("belongs to control = \"dissipation\""),
                            "{what}: {m}"
                        );
                    }
                }
                _ => panic!("no explicit check of the rule of {what}: add one here"),
            }
        }
    }

    #[test]
    fn kinematics_takes_ids_and_the_registry_parameters() {
        let Value::Table(t) = Value::try_from(KinematicsSpec::default()).unwrap() else {
            panic!("not a table")
        };
        let fields: BTreeSet<String> = t.keys().cloned().collect();
        let schema: BTreeSet<String> = keys(KINEMATICS, None)
            .filter(|e| !e.key.starts_with('<'))
            .map(|e| e.key.to_owned())
            .collect();
        assert!(fields == schema, "{}", differ(&fields, &schema));
        // Any other table is a kinematics' parameters: unknown ones are refused on resolving.
        let bad = format!("{}\n[kinematics.zzz]\nx = 1.0\n", text_of_top());
        assert!(resolve(&bad).unwrap_err().contains("zzz"));
        // Every parameter resolves to the registry's default, which the reference shows.
        let ids: Vec<String> = rbsm_kinematics::registry()
            .iter()
            .map(|e| e.id.to_owned())
            .collect();
        let r = Case::from_toml(&text_of_top(), "t.toml")
            .unwrap()
            .resolved(Some(&ids))
            .unwrap();
        let md = markdown();
        for e in rbsm_kinematics::registry() {
            for p in e.params {
                assert_eq!(r.kinematics.params[e.id][p.name], p.default);
                assert!(
                    md.contains(&format!(
                        "| `{}` | float in [{}, {}] | `{}` |",
                        p.name, p.range.0, p.range.1, p.default
                    )),
                    "{}",
                    p.name
                );
            }
        }
    }

    fn text_of_top() -> String {
        minimal(TOP, None).unwrap()
    }

    #[test]
    fn the_renderings_are_tidy_and_end_with_one_newline() {
        for (name, s) in [("text", text()), ("markdown", markdown())] {
            assert!(s.ends_with('\n') && !s.ends_with("\n\n"), "{name}");
            assert!(!s.contains("\n\n\n"), "{name}");
            for line in s.lines() {
                assert_eq!(line, line.trim_end(), "{name}: trailing blanks");
            }
            for e in SCHEMA {
                assert!(s.contains(e.key), "{name}: `{}`", e.key);
            }
        }
        assert_eq!(markdown(), markdown(), "deterministic");
    }
}
