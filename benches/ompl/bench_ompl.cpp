// OMPL side of `reachgrasp bench ompl` (make bench-ompl): OMPL's RRTConnect and RRT (and, with
// a `star_budget` line, RRTstar for that many seconds) on the
// project's planar maps, with the project's collision model ported line for line
// (src/world/planar_arm.rs, src/collision/planar.rs, src/collision/mod.rs):
//   - forward kinematics in degrees, theta += q * (pi / 180), p += len * (cos, sin);
//   - every pixel a link passes through free and inside the map (Amanatides & Woo traversal),
//     walked first by the clearance field (Felzenszwalb-Huttenlocher distance transform of the
//     obstacles and the map's outside, less sqrt(2) + 0.01 px) from both ends while it stays
//     2 px clear, nearer 2 px at a time by the pixels touched (1e-6 px ties: the traversal);
//   - no two non-adjacent links crossing (closed segments, touching counts);
//   - joint ranges as the state space's bounds and checked by the validity checker;
//   - a motion is valid when its end state is valid and its interior samples i/n,
//     n = ceil(|b - a| / resolution), are (the project's ε-step EXTEND: q_new plus interior).
// Every isValid call is one CD call. The configuration check (`check` lines) proves the
// verdicts equal the project's on the same configurations.
//
// Input: a problem file written by `reachgrasp bench ompl` (see parse below).
// Output (stdout, CSV): `check,<map>,<n>,<seconds>,<verdicts 0/1>` and
// `plan,<map>,<planner>,<run>,<solved>,<seconds>,<cd_calls>`.
#include <ompl/base/MotionValidator.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace ob = ompl::base;
namespace og = ompl::geometric;

struct Bitmap {
    long width = 0, height = 0;
    std::vector<uint8_t> cells;  // row-major from y = 0 (the project's bottom row), 1 = occupied
    bool occupied(long x, long y) const {
        if (x < 0 || y < 0 || x >= width || y >= height) return true;
        return cells[y * width + x] != 0;
    }
};

// PBM P4, first row of the file = y = 0.
static Bitmap read_pbm(const std::string &path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw std::runtime_error("cannot open " + path);
    std::string magic;
    Bitmap b;
    f >> magic >> b.width >> b.height;
    if (magic != "P4" || b.width <= 0 || b.height <= 0) throw std::runtime_error(path + ": not a P4 bitmap");
    f.get();
    long row_bytes = (b.width + 7) / 8;
    std::vector<uint8_t> row(row_bytes);
    b.cells.assign(b.width * b.height, 0);
    for (long y = 0; y < b.height; ++y) {
        f.read(reinterpret_cast<char *>(row.data()), row_bytes);
        if (!f) throw std::runtime_error(path + ": truncated");
        for (long x = 0; x < b.width; ++x) b.cells[y * b.width + x] = (row[x / 8] >> (7 - x % 8)) & 1;
    }
    return b;
}

// The squared distance transform of f along one line (Felzenszwalb & Huttenlocher's dt1d).
static void dt1d(const std::vector<double> &f, std::vector<double> &d, std::vector<size_t> &v, std::vector<double> &z) {
    size_t n = f.size(), k = 0;
    v[0] = 0;
    z[0] = -INFINITY;
    z[1] = INFINITY;
    for (size_t q = 1; q < n; ++q) {
        double fq = f[q] + (double)(q * q), s;
        for (;;) {
            size_t p = v[k];
            s = (fq - (f[p] + (double)(p * p))) / (2.0 * ((double)q - (double)p));
            if (s <= z[k]) --k; else break;
        }
        ++k;
        v[k] = q;
        z[k] = s;
        z[k + 1] = INFINITY;
    }
    k = 0;
    for (size_t q = 0; q < n; ++q) {
        while (z[k + 1] < (double)q) ++k;
        size_t p = v[k];
        d[q] = ((double)q - (double)p) * ((double)q - (double)p) + f[p];
    }
}

// Per pixel a lower bound on the distance from any of its points to an obstacle pixel or the
// map's outside, less a 0.01 px margin.
static std::vector<float> clearance_field(const Bitmap &m) {
    long w = m.width, h = m.height, pw = w + 2, ph = h + 2;
    std::vector<double> f(pw * ph);
    for (long i = 0; i < pw * ph; ++i) f[i] = m.occupied(i % pw - 1, i / pw - 1) ? 0.0 : 1e18;
    long n = std::max(pw, ph);
    std::vector<size_t> v(n);
    std::vector<double> z(n + 1);
    for (long y = 0; y < ph; ++y) {
        std::vector<double> line(f.begin() + y * pw, f.begin() + (y + 1) * pw), out(pw);
        dt1d(line, out, v, z);
        std::copy(out.begin(), out.end(), f.begin() + y * pw);
    }
    for (long x = 0; x < pw; ++x) {
        std::vector<double> line(ph), out(ph);
        for (long y = 0; y < ph; ++y) line[y] = f[y * pw + x];
        dt1d(line, out, v, z);
        for (long y = 0; y < ph; ++y) f[y * pw + x] = out[y];
    }
    std::vector<float> c;
    c.reserve(w * h);
    for (long y = 0; y < h; ++y)
        for (long x = 0; x < w; ++x) c.push_back((float)std::max(std::sqrt(f[(y + 1) * pw + x + 1]) - M_SQRT2 - 0.01, 0.0));
    return c;
}

struct Arm {
    double base[2];
    std::vector<double> lengths, lo, hi;
};

struct Pt {
    double x, y;
};

// floor without the libm call plain x86-64 makes of std::floor (as the project's `floor`:
// truncate, step down for negative non-integers; finite coordinates only).
static long floor_l(double v) {
    long i = (long)v;
    return (double)i > v ? i - 1 : i;
}

static bool segment_free(const Bitmap &map, Pt p, Pt q) {
    long x = floor_l(p.x), y = floor_l(p.y);
    long ex = floor_l(q.x), ey = floor_l(q.y);
    double dx = q.x - p.x, dy = q.y - p.y;
    auto axis = [](double d, double start, long cell, long &s, double &t, double &dt) {
        if (d > 0.0) {
            s = 1; t = ((double)(cell + 1) - start) / d; dt = 1.0 / d;
        } else if (d < 0.0) {
            s = -1; t = (start - (double)cell) / -d; dt = -1.0 / d;
        } else {
            s = 0; t = INFINITY; dt = INFINITY;
        }
    };
    long sx, sy;
    double tx, ty, ddx, ddy;
    axis(dx, p.x, x, sx, tx, ddx);
    axis(dy, p.y, y, sy, ty, ddy);
    long max_steps = std::labs(ex - x) + std::labs(ey - y) + 2;
    for (long i = 0; i <= max_steps; ++i) {
        if (map.occupied(x, y)) return false;
        if (x == ex && y == ey) return true;
        if (tx < ty) { x += sx; tx += ddx; } else { y += sy; ty += ddy; }
    }
    return true;
}

static double orient(Pt a, Pt b, Pt c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }
static bool on_segment(Pt a, Pt b, Pt c) {
    return c.x >= std::fmin(a.x, b.x) && c.x <= std::fmax(a.x, b.x) && c.y >= std::fmin(a.y, b.y) && c.y <= std::fmax(a.y, b.y);
}
static bool segments_intersect(Pt a, Pt b, Pt c, Pt d) {
    double d1 = orient(c, d, a), d2 = orient(c, d, b), d3 = orient(a, b, c), d4 = orient(a, b, d);
    if (((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))) return true;
    return (d1 == 0.0 && on_segment(c, d, a)) || (d2 == 0.0 && on_segment(c, d, b)) || (d3 == 0.0 && on_segment(a, b, c)) ||
           (d4 == 0.0 && on_segment(a, b, d));
}

struct Checker {
    const Arm *arm;
    const Bitmap *map;
    std::vector<float> clearance;
    mutable uint64_t calls = 0;
    // Clearance of the pixel holding (x, y), or -1 outside the map.
    double clearance_at(double x, double y) const {
        if (!(x >= 0.0 && y >= 0.0)) return -1.0;
        size_t cx = (size_t)x, cy = (size_t)y;
        if (cx >= (size_t)map->width || cy >= (size_t)map->height) return -1.0;
        return clearance[cy * map->width + cx];
    }
    // The pixels the piece a-b touches: 0 free (none within TIE occupied), 1 blocked (an
    // occupied pixel's inside crossed more than TIE from its edges), 2 a tie.
    int span(Pt pa, Pt pb) const {
        const double TIE = 1e-6;
        bool steep = std::fabs(pb.y - pa.y) > std::fabs(pb.x - pa.x);
        double a0 = steep ? pa.y : pa.x, a1 = steep ? pa.x : pa.y, b0 = steep ? pb.y : pb.x, b1 = steep ? pb.x : pb.y;
        if (a0 > b0) { std::swap(a0, b0); std::swap(a1, b1); }
        double du = b0 - a0, slope = du > 0.0 ? (b1 - a1) / du : 0.0;
        auto v_range = [&](double lo, double hi, double &vlo, double &vhi) {
            lo = std::max(lo, a0); hi = std::min(hi, b0);
            if (lo > hi) return false;
            double v0 = a1 + (lo - a0) * slope, v1 = a1 + (hi - a0) * slope;
            vlo = std::min(v0, v1); vhi = std::max(v0, v1);
            return true;
        };
        bool tie = false;
        for (long u = floor_l(a0 - TIE); u <= floor_l(b0 + TIE); ++u) {
            double vlo, vhi;
            if (!v_range((double)u - TIE, (double)(u + 1) + TIE, vlo, vhi)) continue;
            for (long v = floor_l(vlo - TIE); v <= floor_l(vhi + TIE); ++v) {
                if (!(steep ? map->occupied(v, u) : map->occupied(u, v))) continue;
                double lo, hi;
                if (v_range((double)u + TIE, (double)(u + 1) - TIE, lo, hi) && hi > (double)v + TIE && lo < (double)(v + 1) - TIE) return 1;
                tie = true;
            }
        }
        return tie ? 2 : 0;
    }
    // Walked by clearance from both ends while 2 px clear; nearer, 2 px at a time by the
    // pixels touched; a tie hands the link to the exact traversal.
    bool link_free(Pt p, Pt q) const {
        double dx = q.x - p.x, dy = q.y - p.y, len = std::sqrt(dx * dx + dy * dy);
        if (len == 0.0) return segment_free(*map, p, q);
        double ux = dx / len, uy = dy / len, lo = 0.0, hi = len;
        auto at = [&](double t) { return t == len ? q : Pt{p.x + ux * t, p.y + uy * t}; };
        for (;;) {
            Pt a = at(lo), b = at(hi);
            double ga = clearance_at(a.x, a.y), gb = clearance_at(b.x, b.y);
            // From p's side, then from q's.
            for (int side = 0; side < 2; ++side) {
                bool from_p = side == 0;
                Pt end = from_p ? a : b;
                double g = from_p ? ga : gb, near = from_p ? lo : hi, far = from_p ? hi : lo, next;
                if (g >= 2.0) {
                    next = from_p ? near + g : near - g;
                } else {
                    double t = hi - lo <= 2.0 ? far : (from_p ? near + 2.0 : near - 2.0);
                    int r = span(end, at(t));
                    if (r == 1) return false;
                    if (r == 2) return segment_free(*map, p, q);
                    if (t == far) return true;
                    next = t;
                }
                (from_p ? lo : hi) = next;
                if (lo > hi) return true;
            }
        }
    }
    bool valid(const double *q) const {
        ++calls;
        size_t n = arm->lengths.size();
        for (size_t i = 0; i < n; ++i)
            if (!(q[i] >= arm->lo[i] && q[i] <= arm->hi[i])) return false;
        Pt pts[17];
        Pt p{arm->base[0], arm->base[1]};
        double theta = 0.0;
        pts[0] = p;
        for (size_t i = 0; i < n; ++i) {
            theta += q[i] * (M_PI / 180.0);
            p = Pt{p.x + arm->lengths[i] * std::cos(theta), p.y + arm->lengths[i] * std::sin(theta)};
            pts[i + 1] = p;
        }
        for (size_t i = 0; i < n; ++i)
            if (!link_free(pts[i], pts[i + 1])) return false;
        for (size_t i = 0; i < n; ++i)
            for (size_t j = i + 2; j < n; ++j)
                if (segments_intersect(pts[i], pts[i + 1], pts[j], pts[j + 1])) return false;
        return true;
    }
};

class Validity : public ob::StateValidityChecker {
  public:
    Validity(const ob::SpaceInformationPtr &si, const Checker &c) : ob::StateValidityChecker(si), c_(c) {}
    bool isValid(const ob::State *s) const override { return c_.valid(s->as<ob::RealVectorStateSpace::StateType>()->values); }

  private:
    const Checker &c_;
};

// The end state, then the interior at i/n, i = 1..n-1 (the project's EXTEND and
// MotionValidator::check_motion).
class Motion : public ob::MotionValidator {
  public:
    Motion(const ob::SpaceInformationPtr &si, double resolution) : ob::MotionValidator(si), res_(resolution) {}
    bool checkMotion(const ob::State *s1, const ob::State *s2) const override {
        if (!si_->isValid(s2)) {
            ++invalid_;
            return false;
        }
        const double *a = s1->as<ob::RealVectorStateSpace::StateType>()->values;
        const double *b = s2->as<ob::RealVectorStateSpace::StateType>()->values;
        unsigned dim = si_->getStateDimension();
        double d = 0.0;
        for (unsigned k = 0; k < dim; ++k) d += (b[k] - a[k]) * (b[k] - a[k]);
        auto n = (long)std::ceil(std::sqrt(d) / res_);
        ob::State *q = si_->allocState();
        double *v = q->as<ob::RealVectorStateSpace::StateType>()->values;
        bool ok = true;
        for (long i = 1; i < n && ok; ++i) {
            double t = (double)i / (double)n;
            for (unsigned k = 0; k < dim; ++k) v[k] = a[k] + (b[k] - a[k]) * t;
            ok = si_->isValid(q);
        }
        si_->freeState(q);
        if (ok) ++valid_; else ++invalid_;
        return ok;
    }
    bool checkMotion(const ob::State *s1, const ob::State *s2, std::pair<ob::State *, double> &last) const override {
        // Not used by RRT or RRTConnect; conservative: no valid prefix reported.
        bool ok = checkMotion(s1, s2);
        if (!ok) {
            si_->copyState(last.first, s1);
            last.second = 0.0;
        }
        return ok;
    }

  private:
    double res_;
};

struct MapProblem {
    int id;
    Bitmap map;
    std::vector<double> start, goal;
    std::vector<double> configs;  // n × dof
};

// One timed plan: the checker's count zeroed, `planner` set up on `pdef` and solved for
// `seconds`; whether it found an exact solution and how long it took.
static std::pair<bool, double> timed_solve(const ob::PlannerPtr &planner, const ob::ProblemDefinitionPtr &pdef, Checker &checker, double seconds) {
    planner->setProblemDefinition(pdef);
    planner->setup();
    checker.calls = 0;
    auto t1 = std::chrono::steady_clock::now();
    ob::PlannerStatus st = planner->solve(ob::timedPlannerTerminationCondition(seconds));
    double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    return {st == ob::PlannerStatus::EXACT_SOLUTION, secs};
}

int main(int argc, char **argv) {
    if (argc != 4) {
        std::cerr << "usage: bench_ompl <problem file> <runs> <seed>\n";
        return 2;
    }
    std::string problem_path = argv[1];
    int runs = std::atoi(argv[2]);
    unsigned long seed = std::stoul(argv[3]);
    ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
    ompl::RNG::setSeed(seed);

    std::ifstream in(problem_path);
    if (!in) {
        std::cerr << "error: " << problem_path << ": cannot open\n";
        return 2;
    }
    Arm arm;
    double eps = 0, res = 0, goal_bias = 0, time_limit = 0, star_budget = 0;
    std::vector<MapProblem> maps;
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream ls(line);
        std::string key;
        ls >> key;
        if (key == "base") ls >> arm.base[0] >> arm.base[1];
        else if (key == "link") {
            double l, lo, hi;
            ls >> l >> lo >> hi;
            arm.lengths.push_back(l); arm.lo.push_back(lo); arm.hi.push_back(hi);
        } else if (key == "epsilon") ls >> eps;
        else if (key == "resolution") ls >> res;
        else if (key == "goal_bias") ls >> goal_bias;
        else if (key == "time_limit") ls >> time_limit;
        else if (key == "star_budget") ls >> star_budget;
        else if (key == "map") {
            MapProblem m;
            std::string pbm, configs;
            ls >> m.id >> pbm >> configs;
            m.map = read_pbm(pbm);
            size_t dof = arm.lengths.size();
            m.start.resize(dof); m.goal.resize(dof);
            for (auto &v : m.start) ls >> v;
            for (auto &v : m.goal) ls >> v;
            std::ifstream cf(configs);
            double v;
            while (cf >> v) m.configs.push_back(v);
            maps.push_back(std::move(m));
        } else if (!key.empty() && key[0] != '#') {
            std::cerr << "error: " << problem_path << ": unknown key " << key << "\n";
            return 2;
        }
    }
    const unsigned dof = arm.lengths.size();
    if (dof == 0 || dof > 16 || eps <= 0 || res <= 0) {
        std::cerr << "error: " << problem_path << ": needs links (1-16), epsilon and resolution\n";
        return 2;
    }
    std::cout.precision(17);
    for (auto &m : maps) {
        Checker checker{&arm, &m.map, clearance_field(m.map)};
        // The checker alone on the project's configurations: its cost per call and verdicts.
        size_t n = m.configs.size() / dof;
        std::string verdicts(n, '0');
        // The fastest of three passes (the first warms the caches, as planning does).
        double dt = INFINITY;
        for (int pass = 0; pass < 3; ++pass) {
            auto t0 = std::chrono::steady_clock::now();
            for (size_t i = 0; i < n; ++i) verdicts[i] = checker.valid(&m.configs[i * dof]) ? '1' : '0';
            dt = std::min(dt, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
        std::cout << "check," << m.id << "," << n << "," << dt << "," << verdicts << "\n";

        auto space = std::make_shared<ob::RealVectorStateSpace>(dof);
        ob::RealVectorBounds bounds(dof);
        for (unsigned k = 0; k < dof; ++k) { bounds.setLow(k, arm.lo[k]); bounds.setHigh(k, arm.hi[k]); }
        space->setBounds(bounds);
        auto si = std::make_shared<ob::SpaceInformation>(space);
        si->setStateValidityChecker(std::make_shared<Validity>(si, checker));
        si->setMotionValidator(std::make_shared<Motion>(si, res));
        si->setup();
        ob::ScopedState<ob::RealVectorStateSpace> start(space), goal(space);
        for (unsigned k = 0; k < dof; ++k) { start[k] = m.start[k]; goal[k] = m.goal[k]; }
        for (const char *name : {"rrt-connect", "goal-biased-rrt"}) {
            for (int r = 0; r < runs; ++r) {
                auto pdef = std::make_shared<ob::ProblemDefinition>(si);
                pdef->setStartAndGoalStates(start, goal);
                ob::PlannerPtr planner;
                if (std::string(name) == "rrt-connect") {
                    auto p = std::make_shared<og::RRTConnect>(si);
                    p->setRange(eps);
                    planner = p;
                } else {
                    auto p = std::make_shared<og::RRT>(si);
                    p->setRange(eps);
                    p->setGoalBias(goal_bias);
                    planner = p;
                }
                std::pair<bool, double> res = timed_solve(planner, pdef, checker, time_limit);
                bool solved = res.first;
                double secs = res.second;
                std::cout << "plan," << m.id << "," << name << "," << r << "," << (solved ? 1 : 0) << "," << secs << "," << checker.calls << "\n";
            }
        }
        // RRT* on path length (the state space's Euclidean distance, degrees) for the whole
        // budget: its length at the end. Goal bias 0.05 (OMPL's default, ours too); k-nearest
        // rewiring (OMPL's default).
        for (int r = 0; star_budget > 0 && r < runs; ++r) {
            auto pdef = std::make_shared<ob::ProblemDefinition>(si);
            pdef->setStartAndGoalStates(start, goal);
            auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
            objective->setCostThreshold(ob::Cost(0.0));  // never satisfied: use the whole budget
            pdef->setOptimizationObjective(objective);
            auto p = std::make_shared<og::RRTstar>(si);
            p->setRange(eps);
            p->setGoalBias(0.05);
            std::pair<bool, double> res = timed_solve(p, pdef, checker, star_budget);
            bool solved = res.first;
            double secs = res.second;
            double length = solved ? pdef->getSolutionPath()->as<og::PathGeometric>()->length() : NAN;
            std::cout << "star," << m.id << "," << r << "," << (solved ? 1 : 0) << "," << length << "," << secs << "," << checker.calls << "\n";
        }
    }
    return 0;
}
