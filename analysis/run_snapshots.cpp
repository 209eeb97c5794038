#include "analysis/run_snapshots.hpp"

namespace silo::analysis {

CgSnapshot to_cg_snapshot(const Snapshot& s, const ParticleAttributes& particle, bool with_contacts) {
    CgSnapshot cg;
    cg.time = s.time;
    cg.particles.reserve(s.id.size());
    for (std::size_t k = 0; k < s.id.size(); ++k) {
        CgParticle p;
        p.id = static_cast<long>(s.id[k]);
        p.x = {s.position[k].x, s.position[k].y, s.position[k].z};
        p.v = {s.velocity[k].x, s.velocity[k].y, s.velocity[k].z};
        p.axis = {s.axis[k].x, s.axis[k].y, s.axis[k].z};
        p.volume = particle.volume;
        p.mass = particle.mass;
        cg.particles.push_back(p);
    }
    if (with_contacts) {
        cg.contacts.reserve(s.contacts.size());
        for (const ContactRecord& c : s.contacts)
            cg.contacts.push_back({c.i, c.j, {c.point.x, c.point.y, c.point.z}, {c.force.x, c.force.y, c.force.z}});
    }
    return cg;
}

}  // namespace silo::analysis
