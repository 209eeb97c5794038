#include "campaign/batching.hpp"

#include <algorithm>
#include <cstdlib>

#include "campaign/campaign_file.hpp"
#include "campaign/layout.hpp"
#include "engine/io/json_file.hpp"

namespace silo::campaign {
namespace fs = std::filesystem;
using nlohmann::json;

json batch_signature(const db::Task& task) {
    const json cfg = simulate_config_of(task);
    const json time = cfg.value("time", json::object());
    return {time.value("dt", json()), time.value("sample_interval", json()), time.value("snapshot_interval", json()),
            cfg.value("protocol", json())};
}

std::int64_t resume_step(const fs::path& campaign_dir, const std::string& id) {
    const fs::path run = layout::run_dir(layout::task_dir(campaign_dir, id));
    if (fs::exists(run / "result.json")) return -1;
    std::int64_t step = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(run / "checkpoints", ec)) {
        const std::string n = e.path().filename().string();
        if (n.rfind("ckpt_", 0) == 0 && e.path().extension() == ".ckpt")
            step = std::max<std::int64_t>(step, std::atoll(n.c_str() + 5));
    }
    return step;
}

fs::path write_batch_file(const fs::path& campaign_dir, const std::vector<db::Task>& members) {
    const fs::path batch_dir = layout::batches(campaign_dir);
    fs::create_directories(batch_dir);
    json list = json::array();
    for (const db::Task& t : members) {
        write_json_atomically(layout::task_config(layout::task_dir(campaign_dir, t.id)), simulate_config_of(t));
        list.push_back({{"config", "../tasks/" + layout::config_from_tasks_root(t.id)},
                        {"out", "../tasks/" + layout::run_dir_from_tasks_root(t.id)}});
    }
    const fs::path batch_file = batch_dir / (members.at(0).id + "-x" + std::to_string(members.size()) + ".json");
    write_json_atomically(batch_file, list);
    return batch_file;
}

}  // namespace silo::campaign
