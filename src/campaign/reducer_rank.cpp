// SPDX-License-Identifier: GPL-3.0-or-later
// The reducer rank (campaign.md §3): the running ensemble statistics, so
// that the master never waits on them.
#include "roles.hpp"

#include "dustgrow/campaign/reducer.hpp"
#include "dustgrow/campaign/serialize.hpp"

#include <chrono>
#include <thread>

namespace dustgrow::campaign::roles {

bool reducer_loop(Comm& comm) {
    Reducer reducer;
    while (true) {
        std::optional<Message> m = comm.poll();
        if (!m) {
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
            continue;
        }
        if (m->tag == tag_reduce_add) {
            ByteReader in(m->bytes);
            reducer.add(decode_task_metrics(in));
        } else if (m->tag == tag_reduce_request) {
            ByteWriter out;
            encode(out, reducer.summarize());
            comm.send(m->source, tag_reduce_summary, out.bytes());
        } else if (m->tag == tag_exit) {
            ByteReader in(m->bytes);
            return in.boolean();
        }
    }
}

} // namespace dustgrow::campaign::roles
