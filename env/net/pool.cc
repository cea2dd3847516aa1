#include "env/net/pool.h"

#include <armenv_msgs/announce_t.hpp>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "env/net/discovery.h"
#include "env/net/protocol.h"
#include "env/net/wire.h"

namespace armenv::net {
namespace {

using Clock = std::chrono::steady_clock;

// longest single wait on the transport, so heartbeats are checked on time
constexpr int kPumpSliceMs = 50;
// messages handled at most before a call checks heartbeats (those queued while the caller was
// busy elsewhere: a learner's pause must not look like a silent server)
constexpr int kDrainMessages = 10000;

double Seconds() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::string Hex(int64_t v) {
  char text[24];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(v));
  return text;
}

// (kind, the pool env ids of the rows, obs_dim, the served spec hash) => an OK batch of those
// rows with every column sized: rewards and flags 0, discounts 1, no observations yet, no loss
PoolBatch EmptyBatch(int8_t kind, const std::vector<int32_t>& ids, int32_t obs_dim,
                     int64_t spec_hash) {
  PoolBatch out;
  armenv_msgs::batch_reply_t& r = out.reply;
  r = armenv_msgs::batch_reply_t{};
  const int n = static_cast<int>(ids.size());
  r.kind = kind;
  r.status = kStatusOk;
  r.num_envs = n;
  r.obs_dim = obs_dim;
  r.env_ids = ids;
  r.spec_hash = spec_hash;
  r.observation.resize(n);
  r.reward.assign(n, 0);
  r.terminated.assign(n, 0);
  r.truncated.assign(n, 0);
  r.diverged.assign(n, 0);
  r.step_type.assign(n, 0);
  r.discount.assign(n, 1);
  r.episode_step.assign(n, 0);
  r.action_clipped.assign(n, 0);
  r.success.assign(n, 0);
  out.lost.resize(n);
  return out;
}

}  // namespace

uint64_t MovedEnvSeed(uint64_t seed, uint64_t k, int moves) {
  return SplitMix64(SplitMix64(SplitMix64(seed) ^ k) ^ static_cast<uint64_t>(moves));
}

int64_t ServedEnvHash(const ServedSpec& spec) {
  return static_cast<int64_t>(Fnv1a64(reinterpret_cast<const uint8_t*>(spec.document.data()),
                                      static_cast<int64_t>(spec.document.size())));
}

std::string ServedEnvDifferences(const ServedSpec& a, const ServedSpec& b) {
  return DescribeSpecDifferences(a.document, b.document);
}

struct Pool::Slot {
  std::vector<Lane> lanes;
  int max_per_request = 1;
  double last_heartbeat_s = -1;  // -1: never heard
  // the newest utime heard from this incarnation (its spec reply, its heartbeats), us
  int64_t newest_utime_us = INT64_MIN;
  std::vector<char> used;  // (capacity) local env ids taken by pool envs
};

Pool::Pool(Transport* transport, PoolOptions options)
    : transport_(transport), options_(std::move(options)) {
  if (options_.num_envs < 1) throw std::invalid_argument("a pool needs at least one env");
  if (options_.batch_size < 0 || options_.batch_size > options_.num_envs) {
    throw std::invalid_argument("batch_size " + std::to_string(options_.batch_size) +
                                " outside 0.." + std::to_string(options_.num_envs));
  }
  if (options_.batch_size == 0) options_.batch_size = options_.num_envs;
  if (options_.discover_ms < 0 || !(options_.heartbeat_timeout_s >= 0)) {
    throw std::invalid_argument("discover_ms and heartbeat_timeout_s must be >= 0");
  }
  for (const std::string& name : options_.servers) {
    if (!ValidServerName(name)) {
      throw std::invalid_argument("server name '" + name +
                                  "' must be 1-32 characters of [A-Za-z0-9_-]");
    }
  }
  announce_token_ = transport_->Subscribe(
      kAnnounceChannel, [this](const std::string&, const uint8_t* d, int n) { OnAnnounce(d, n); });
  try {
    FindServers();
    last_obs_.assign(options_.num_envs, std::vector<double>(spec_.obs_dim, 0.0));
    in_flight_.assign(options_.num_envs, 0);
    queued_.resize(options_.num_envs);
    answer_with_reset_.assign(options_.num_envs, 0);
    was_reset_.assign(options_.num_envs, 0);
    placement_.resize(options_.num_envs);
    std::vector<int32_t> all(options_.num_envs);
    for (int k = 0; k < options_.num_envs; ++k) all[k] = k;
    Place(all);
  } catch (...) {
    transport_->Unsubscribe(announce_token_);
    throw;
  }
}

Pool::~Pool() { transport_->Unsubscribe(announce_token_); }

void Pool::OnAnnounce(const uint8_t* data, int size) {
  armenv_msgs::announce_t a;
  if (!options_.auth.Verify(data, size) || !DecodeAnnounce(options_.auth, data, size, &a) ||
      !ValidServerName(a.server_name) || a.incarnation_id == 0 ||
      a.protocol_version != kProtocolVersion) {
    return;
  }
  // under a key a heartbeat may be a recording: it counts only inside the acceptance window,
  // and for a pool server only when newer than what its incarnation last sent (a replay of an
  // earlier run's heartbeat is older than the running one's spec reply and heartbeats)
  const bool keyed = options_.auth.enabled();
  if (!options_.auth.Fresh(a.utime, NowMicros())) return;
  bool known = false;
  for (size_t s = 0; s < servers_.size(); ++s) {
    if (servers_[s].name != a.server_name) continue;
    Slot& slot = *slots_[s];
    if (keyed && a.utime <= slot.newest_utime_us) {
      known = true;
      continue;
    }
    if (servers_[s].incarnation_id == a.incarnation_id) {
      known = true;
      slot.last_heartbeat_s = Seconds();
      slot.newest_utime_us = std::max(slot.newest_utime_us, a.utime);
    } else if (servers_[s].alive) {
      // the name under a new incarnation: the server restarted and its envs' state is gone
      restarted_.push_back(static_cast<int>(s));
    }
  }
  if (!known) heard_[a.server_name] = {a.incarnation_id, a.num_envs};
}

void Pool::FindServers() {
  // listen: for every server (discovery), or until each named one was heard
  const auto deadline = Clock::now() + std::chrono::milliseconds(options_.discover_ms);
  auto all_heard = [&] {
    if (options_.servers.empty()) return false;
    for (const std::string& n : options_.servers) {
      if (!heard_.count(n)) return false;
    }
    return true;
  };
  while (Clock::now() < deadline && !all_heard()) transport_->Handle(kPumpSliceMs);
  std::vector<std::string> names = options_.servers;
  if (names.empty()) {
    for (const auto& [name, info] : heard_) names.push_back(name);
    if (names.empty()) {
      throw std::runtime_error("no armenv server announced itself on " +
                               std::string(kAnnounceChannel) + " within " +
                               std::to_string(options_.discover_ms) + " ms");
    }
  }
  for (size_t i = 0; i < names.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (names[i] == names[j]) throw std::invalid_argument("server '" + names[i] + "' twice");
    }
  }
  for (const std::string& name : names) {
    auto it = heard_.find(name);
    AddServer(name, it == heard_.end() ? 0 : it->second.second,
              it == heard_.end() ? 0 : it->second.first);
  }
  // the room for the pool's envs
  int room = 0;
  for (const PoolServer& s : servers_) room += s.capacity;
  if (room < options_.num_envs) {
    throw std::invalid_argument(std::to_string(options_.num_envs) + " pool envs but the " +
                                std::to_string(servers_.size()) + " server(s) host " +
                                std::to_string(room));
  }
}

void Pool::AddServer(const std::string& name, int capacity, int64_t incarnation) {
  auto slot = std::make_unique<Slot>();
  Lane lane;
  lane.client = std::make_unique<Client>(
      transport_,
      ClientOptions{name, options_.timeout_ms, options_.max_attempts, 0, options_.auth});
  const ServedSpec& spec = lane.client->Spec();
  const int64_t served = ServedEnvHash(spec);
  if (servers_.empty()) {
    spec_ = spec;
    served_hash_ = served;
  } else if (served != served_hash_) {
    throw std::invalid_argument("server '" + name + "' serves another env than server '" +
                                servers_.front().name + "': " + ServedEnvDifferences(spec, spec_));
  }
  PoolServer s;
  s.name = name;
  s.incarnation_id = spec.incarnation_id;
  // the announced capacity, never more than the spec's envs
  s.capacity = capacity > 0 && incarnation == spec.incarnation_id
                   ? std::min(capacity, spec.num_envs)
                   : spec.num_envs;
  slot->max_per_request = spec.max_envs_per_request;
  slot->used.assign(s.capacity, 0);
  if (incarnation == spec.incarnation_id) slot->last_heartbeat_s = Seconds();
  slot->newest_utime_us = spec.utime;
  slot->lanes.push_back(std::move(lane));
  heard_.erase(name);
  servers_.push_back(std::move(s));
  slots_.push_back(std::move(slot));
  spec_.num_envs = options_.num_envs;
}

void Pool::Place(const std::vector<int32_t>& pool_ids) {
  // how many of them each live server takes: one at a time to the server left least full
  // (envs / capacity), the lowest index on a tie, which is placement by capacity
  const size_t n = servers_.size();
  std::vector<int> add(n, 0);
  for (size_t i = 0; i < pool_ids.size(); ++i) {
    int best = -1;
    for (size_t s = 0; s < n; ++s) {
      const PoolServer& srv = servers_[s];
      if (!srv.alive || srv.envs + add[s] >= srv.capacity) continue;
      if (best < 0 ||
          static_cast<double>(srv.envs + add[s] + 1) / srv.capacity <
              static_cast<double>(servers_[best].envs + add[best] + 1) / servers_[best].capacity) {
        best = static_cast<int>(s);
      }
    }
    if (best < 0) {
      throw std::runtime_error("no live server has room for " +
                               std::to_string(pool_ids.size() - i) + " more env(s)");
    }
    ++add[best];
  }
  // contiguous blocks in server order, each on the server's lowest free env ids
  std::vector<int32_t> sorted = pool_ids;
  std::sort(sorted.begin(), sorted.end());
  size_t next = 0;
  for (size_t s = 0; s < n; ++s) {
    std::vector<char>& used = slots_[s]->used;
    int32_t local = 0;
    for (int c = 0; c < add[s]; ++c, ++next) {
      while (used[local]) ++local;
      used[local] = 1;
      Placement& p = placement_[sorted[next]];
      p.server = static_cast<int>(s);
      p.env = local;
      ++servers_[s].envs;
    }
  }
}

Pool::Lane* Pool::FreeLane(int server) {
  Slot& slot = *slots_[server];
  for (Lane& lane : slot.lanes) {
    if (!lane.client->in_flight()) return &lane;
  }
  Lane lane;
  lane.client =
      std::make_unique<Client>(transport_, ClientOptions{servers_[server].name, options_.timeout_ms,
                                                         options_.max_attempts, 0, options_.auth});
  slot.lanes.push_back(std::move(lane));
  Lane* out = &slot.lanes.back();
  // a new lane learns the spec; another incarnation there means the server restarted
  if (out->client->Spec().incarnation_id != servers_[server].incarnation_id) {
    throw ProtocolError("server '" + servers_[server].name + "' now runs incarnation " +
                        Hex(out->client->Spec().incarnation_id) + ", the pool's is " +
                        Hex(servers_[server].incarnation_id) + " (it restarted)");
  }
  return out;
}

void Pool::Scatter(Op op, const std::vector<int32_t>& pool_ids, const std::vector<int64_t>& seeds,
                   const ResetOptionValues& options, int8_t mode,
                   const std::vector<std::vector<double>>& actions, int chunk) {
  const ModeSpec* served = op == Op::kStep ? spec_.FindMode(mode) : nullptr;
  const int a = served ? served->size() : 0;
  // per server, in the order asked: (pool ids, their rows in the call)
  std::vector<std::vector<size_t>> rows(servers_.size());
  for (size_t i = 0; i < pool_ids.size(); ++i) {
    const int32_t k = pool_ids[i];
    in_flight_[k] = 1;
    ++in_flight_count_;
    if (op == Op::kStep && !queued_[k].empty()) {
      // a moved env: its cut episode or its reset answers this step, nothing acts
      done_[k] = std::move(queued_[k].front());
      queued_[k].pop_front();
      done_order_.push_back(k);
      continue;
    }
    queued_[k].clear();
    rows[placement_[k].server].push_back(i);
  }
  for (size_t s = 0; s < servers_.size(); ++s) {
    const int per = std::max(1, std::min(slots_[s]->max_per_request, chunk));
    for (size_t b = 0; b < rows[s].size(); b += per) {
      const size_t e = std::min(rows[s].size(), b + per);
      std::vector<int32_t> local, ids;
      std::vector<int64_t> part_seeds;
      std::vector<double> flat;
      for (size_t r = b; r < e; ++r) {
        const size_t i = rows[s][r];
        ids.push_back(pool_ids[i]);
        local.push_back(placement_[pool_ids[i]].env);
        if (!seeds.empty()) part_seeds.push_back(seeds[i]);
        if (op == Op::kStep) {
          if (static_cast<int>(actions[i].size()) != a) {
            throw std::invalid_argument("env " + std::to_string(pool_ids[i]) + ": " +
                                        std::to_string(actions[i].size()) +
                                        " action values, expected " + std::to_string(a));
          }
          flat.insert(flat.end(), actions[i].begin(), actions[i].end());
        }
      }
      Lane* lane = nullptr;
      try {
        lane = FreeLane(static_cast<int>(s));
        if (op == Op::kStep) {
          lane->client->StartStep(local, mode, flat);
        } else {
          lane->client->StartReset(local, part_seeds, options);
        }
      } catch (const TimeoutError& e) {
        failed_.emplace_back(static_cast<int>(s), e.what());
      } catch (const ProtocolError& e) {
        failed_.emplace_back(static_cast<int>(s), e.what());
      }
      if (lane != nullptr) {
        lane->pool_ids = ids;
        lane->op = op;
      } else {
        // nothing went out: these envs are answered by the server's failover
        for (int32_t k : ids) lost_unsent_.emplace_back(static_cast<int>(s), k);
      }
    }
  }
  HandleFailures();
}

void Pool::Collect(int server, Op op, const armenv_msgs::batch_reply_t& r,
                   const std::vector<int32_t>& ids, bool queue) {
  PoolServer& srv = servers_[server];
  ++srv.requests;
  (op == Op::kStep ? srv.env_steps : srv.env_resets) += static_cast<int64_t>(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) {
    const int32_t k = ids[i];
    Row row;
    row.obs = r.observation[i];
    row.reward = r.reward[i];
    row.terminated = r.terminated[i];
    row.truncated = r.truncated[i];
    row.diverged = r.diverged[i];
    row.step_type = r.step_type[i];
    row.discount = r.discount[i];
    row.episode_step = r.episode_step[i];
    row.action_clipped = r.action_clipped.empty() ? 0 : r.action_clipped[i];
    row.success = r.success.empty() ? 0 : r.success[i];
    last_obs_[k] = row.obs;
    if (queue) {
      queued_[k].push_back(std::move(row));
    } else {
      done_[k] = std::move(row);
      done_order_.push_back(k);
    }
  }
}

void Pool::PumpOnce(int wait_ms) {
  if (wait_ms > 0) {
    if (transport_->Handle(std::min(wait_ms, kPumpSliceMs)) < 0) {
      throw std::runtime_error("LCM failed while the pool waited for replies");
    }
  }
  for (size_t s = 0; s < servers_.size(); ++s) {
    if (!servers_[s].alive) continue;
    Slot& slot = *slots_[s];
    for (Lane& lane : slot.lanes) {
      if (!lane.client->in_flight()) continue;
      try {
        if (!lane.client->Poll()) continue;
        const armenv_msgs::batch_reply_t r = lane.client->Finish();
        std::vector<int32_t> ids = std::move(lane.pool_ids);
        lane.pool_ids.clear();
        servers_[s].round_trip_s += lane.client->last_round_trip_s();
        Collect(static_cast<int>(s), lane.op, r, ids, false);
      } catch (const TimeoutError& e) {
        failed_.emplace_back(static_cast<int>(s), e.what());
        break;
      } catch (const ProtocolError& e) {
        failed_.emplace_back(static_cast<int>(s), e.what());
        break;
      } catch (const RequestError& e) {
        if (e.status() == kStatusFailedPrecondition &&
            std::string(e.what()).find("incarnation") != std::string::npos) {
          failed_.emplace_back(static_cast<int>(s), e.what());
          break;
        }
        // the request's own error (bad action, bad env): nothing acted; the caller hears it
        for (int32_t k : lane.pool_ids) {
          in_flight_[k] = 0;
          --in_flight_count_;
        }
        lane.pool_ids.clear();
        if (!error_) error_ = std::current_exception();
      }
    }
  }
  CheckHeartbeats();
  HandleFailures();
}

void Pool::Drain() {
  // messages that arrived while the caller was busy (heartbeats above all), bounded
  for (int i = 0; i < kDrainMessages && transport_->Handle(0) > 0; ++i) {
  }
}

void Pool::CheckHeartbeats() {
  for (int s : restarted_) {
    if (servers_[s].alive) {
      failed_.emplace_back(
          s, "server '" + servers_[s].name + "' announces a new incarnation (it restarted)");
    }
  }
  restarted_.clear();
  if (options_.heartbeat_timeout_s <= 0) return;
  const double now = Seconds();
  for (size_t s = 0; s < servers_.size(); ++s) {
    const double last = slots_[s]->last_heartbeat_s;
    if (servers_[s].alive && last >= 0 && now - last > options_.heartbeat_timeout_s) {
      char text[64];
      std::snprintf(text, sizeof(text), "%.1f s", now - last);
      failed_.emplace_back(static_cast<int>(s),
                           "server '" + servers_[s].name + "' sent no heartbeat for " + text);
    }
  }
}

void Pool::HandleFailures() {
  if (failed_.empty() || handling_failures_) return;
  handling_failures_ = true;
  try {
    while (!failed_.empty()) {
      // mark every failed server dead, cut what its envs had in flight, collect them to move
      std::vector<int32_t> to_move;
      while (!failed_.empty()) {
        const auto [s, reason] = failed_.front();
        failed_.pop_front();
        if (servers_[s].alive) MarkDead(s, reason, &to_move);
      }
      if (to_move.empty()) break;
      // new incarnations of pool servers heard meanwhile join as empty servers
      std::vector<std::string> fresh;
      for (const auto& [name, info] : heard_) {
        for (const PoolServer& srv : servers_) {
          if (srv.name == name) {
            fresh.push_back(name);
            break;
          }
        }
      }
      for (const std::string& name : fresh) {
        try {
          AddServer(name, heard_.count(name) ? heard_[name].second : 0,
                    heard_.count(name) ? heard_[name].first : 0);
        } catch (const std::exception&) {
          heard_.erase(name);  // not (or not yet) serving the pool's env
        }
      }
      Place(to_move);
      ResetMoved(to_move);
    }
  } catch (...) {
    handling_failures_ = false;
    throw;
  }
  handling_failures_ = false;
}

void Pool::MarkDead(int s, const std::string& reason, std::vector<int32_t>* to_move) {
  PoolServer& srv = servers_[s];
  srv.alive = false;
  srv.lost_reason = reason;
  Slot& slot = *slots_[s];
  for (Lane& lane : slot.lanes) {
    srv.retries += lane.client->stats().retries;
    // a lane with pool envs has a request unanswered (in flight, or timed out)
    if (lane.pool_ids.empty()) continue;
    lane.client->Abandon();
    for (int32_t k : lane.pool_ids) {
      if (lane.op == Op::kReset) {
        answer_with_reset_[k] = 1;  // the move's reset answers the lost reset
      } else {
        done_[k] = CutRow(k, reason);
        done_order_.push_back(k);
      }
    }
  }
  slot.lanes.clear();
  for (int k = 0; k < options_.num_envs; ++k) {
    if (placement_[k].server != s) continue;
    // an env the caller holds (not in flight): its next step reports the cut episode
    if (!in_flight_[k] && queued_[k].empty()) queued_[k].push_back(CutRow(k, reason));
    placement_[k].server = -1;
    ++placement_[k].moves;
    to_move->push_back(k);
  }
  // envs whose request never went out to it
  for (auto it = lost_unsent_.begin(); it != lost_unsent_.end();) {
    if (it->first != s) {
      ++it;
      continue;
    }
    const int32_t k = it->second;
    if (in_flight_[k] && !done_.count(k)) {
      done_[k] = CutRow(k, reason);
      done_order_.push_back(k);
    }
    it = lost_unsent_.erase(it);
  }
  srv.envs = 0;
  std::fill(slot.used.begin(), slot.used.end(), 0);
}

Pool::Row Pool::CutRow(int32_t k, const std::string& reason) const {
  Row row;
  row.obs = last_obs_[k];
  row.truncated = 1;
  row.step_type = kStepLast;
  row.discount = 1.0;
  row.lost = reason;
  return row;
}

void Pool::ResetMoved(const std::vector<int32_t>& pool_ids) {
  // per new server, a blocking reset of its moved envs (a failure there is handled by the loop
  // in HandleFailures, which moves them again)
  std::map<int, std::vector<int32_t>> by_server;
  for (int32_t k : pool_ids) by_server[placement_[k].server].push_back(k);
  for (auto& [s, ids] : by_server) {
    std::vector<int32_t> local;
    std::vector<int64_t> seeds;
    for (int32_t k : ids) {
      local.push_back(placement_[k].env);
      seeds.push_back(static_cast<int64_t>(MovedEnvSeed(seed_, k, placement_[k].moves)));
    }
    try {
      Lane* lane = FreeLane(s);
      const armenv_msgs::batch_reply_t r = lane->client->ResetBatch(local, seeds);
      servers_[s].round_trip_s += lane->client->last_round_trip_s();
      // the reset answers a lost reset now, or the env's next step (step type FIRST)
      Collect(s, Op::kReset, r, ids, true);
      for (int32_t k : ids) {
        if (answer_with_reset_[k] && in_flight_[k]) {
          done_[k] = std::move(queued_[k].back());
          queued_[k].pop_back();
          done_order_.push_back(k);
        }
        answer_with_reset_[k] = 0;
      }
    } catch (const TimeoutError& e) {
      failed_.emplace_back(s, e.what());
    } catch (const ProtocolError& e) {
      failed_.emplace_back(s, e.what());
    }
  }
}

PoolBatch Pool::Take(const std::vector<int32_t>& pool_ids) {
  PoolBatch out = EmptyBatch(kKindStep, pool_ids, spec_.obs_dim, served_hash_);
  armenv_msgs::batch_reply_t& r = out.reply;
  const int n = static_cast<int>(pool_ids.size());
  for (int i = 0; i < n; ++i) {
    const int32_t k = pool_ids[i];
    auto it = done_.find(k);
    Row& row = it->second;
    r.observation[i] = std::move(row.obs);
    r.reward[i] = row.reward;
    r.terminated[i] = row.terminated;
    r.truncated[i] = row.truncated;
    r.diverged[i] = row.diverged;
    r.step_type[i] = row.step_type;
    r.discount[i] = row.discount;
    r.episode_step[i] = row.episode_step;
    r.action_clipped[i] = row.action_clipped;
    r.success[i] = row.success;
    out.lost[i] = std::move(row.lost);
    done_.erase(it);
    in_flight_[k] = 0;
    --in_flight_count_;
  }
  return out;
}

int Pool::WaitMs() const {
  int wait = kPumpSliceMs;
  for (size_t s = 0; s < servers_.size(); ++s) {
    if (!servers_[s].alive) continue;
    for (const Lane& lane : slots_[s]->lanes) {
      if (lane.client->in_flight()) wait = std::min(wait, lane.client->PollDueMs());
    }
  }
  return std::max(1, wait);
}

PoolBatch Pool::Gather(const std::vector<int32_t>& pool_ids) {
  auto ready = [&] {
    for (int32_t k : pool_ids) {
      if (in_flight_[k] && !done_.count(k)) return false;
    }
    return true;
  };
  while (!ready()) PumpOnce(WaitMs());
  if (error_) {
    // a request's own error: the envs that did act are returned to nobody; say what failed
    std::exception_ptr e = error_;
    error_ = nullptr;
    for (int32_t k : pool_ids) {
      if (in_flight_[k]) {
        done_.erase(k);
        in_flight_[k] = 0;
        --in_flight_count_;
      }
    }
    done_order_.clear();
    std::rethrow_exception(e);
  }
  // order of finishing is Recv's business only
  done_order_.erase(std::remove_if(done_order_.begin(), done_order_.end(),
                                   [&](int32_t k) {
                                     return std::find(pool_ids.begin(), pool_ids.end(), k) !=
                                            pool_ids.end();
                                   }),
                    done_order_.end());
  return Take(pool_ids);
}

void Pool::CheckIds(const std::vector<int32_t>& ids) const {
  std::vector<char> seen(options_.num_envs, 0);
  for (int32_t k : ids) {
    if (k < 0 || k >= options_.num_envs) {
      throw std::invalid_argument("pool env id " + std::to_string(k) + " outside 0.." +
                                  std::to_string(options_.num_envs - 1));
    }
    if (seen[k]++) throw std::invalid_argument("pool env id " + std::to_string(k) + " twice");
    if (in_flight_[k]) {
      throw std::invalid_argument("pool env " + std::to_string(k) + " is in flight (Recv it)");
    }
  }
  if (ids.empty()) throw std::invalid_argument("no env ids");
}

PoolBatch Pool::ResetAll(uint64_t seed) {
  seed_ = seed;
  std::vector<int32_t> ids(options_.num_envs);
  std::vector<int64_t> seeds(options_.num_envs);
  for (int k = 0; k < options_.num_envs; ++k) {
    ids[k] = k;
    seeds[k] = static_cast<int64_t>(PoolEnvSeed(seed, k));
  }
  return Reset(ids, seeds);
}

PoolBatch Pool::Reset(const std::vector<int32_t>& env_ids, const std::vector<int64_t>& seeds,
                      const ResetOptionValues& options) {
  if (in_flight_count_ > 0) throw std::logic_error("Reset while envs are in flight: Recv first");
  CheckIds(env_ids);
  if (!seeds.empty() && seeds.size() != env_ids.size()) {
    throw std::invalid_argument(std::to_string(seeds.size()) + " seeds for " +
                                std::to_string(env_ids.size()) + " envs");
  }
  Drain();
  CheckHeartbeats();
  HandleFailures();
  Scatter(Op::kReset, env_ids, seeds, options, 0, {}, options_.num_envs);
  PoolBatch out = Gather(env_ids);
  for (int32_t k : env_ids) was_reset_[k] = 1;
  out.reply.kind = kKindReset;
  return out;
}

PoolBatch Pool::Step(int8_t mode, const std::vector<std::vector<double>>& actions) {
  std::vector<int32_t> ids(options_.num_envs);
  for (int k = 0; k < options_.num_envs; ++k) ids[k] = k;
  return Step(ids, mode, actions);
}

PoolBatch Pool::Step(const std::vector<int32_t>& env_ids, int8_t mode,
                     const std::vector<std::vector<double>>& actions) {
  if (in_flight_count_ > 0) throw std::logic_error("Step while envs are in flight: Recv first");
  Send(env_ids, mode, actions, options_.num_envs);
  return Gather(env_ids);
}

void Pool::Send(const std::vector<int32_t>& env_ids, int8_t mode,
                const std::vector<std::vector<double>>& actions) {
  Send(env_ids, mode, actions, options_.batch_size);
}

void Pool::Send(const std::vector<int32_t>& env_ids, int8_t mode,
                const std::vector<std::vector<double>>& actions, int chunk) {
  CheckIds(env_ids);
  if (actions.size() != env_ids.size()) {
    throw std::invalid_argument(std::to_string(actions.size()) + " actions for " +
                                std::to_string(env_ids.size()) + " envs");
  }
  // what the servers would refuse, refused here before any of them acts (a pool call is all
  // or nothing like one request)
  const ModeSpec* served = spec_.FindMode(mode);
  if (served == nullptr) {
    throw std::invalid_argument("action mode " + std::to_string(mode) +
                                " is not one the servers offer");
  }
  const int dim = served->size();
  for (size_t i = 0; i < actions.size(); ++i) {
    const std::string env = "pool env " + std::to_string(env_ids[i]) + ": ";
    if (static_cast<int>(actions[i].size()) != dim) {
      throw std::invalid_argument(env + std::to_string(actions[i].size()) +
                                  " action values, expected " + std::to_string(dim));
    }
    for (double v : actions[i]) {
      if (!std::isfinite(v)) throw std::invalid_argument(env + "non-finite action");
    }
    if (!was_reset_[env_ids[i]]) throw std::invalid_argument(env + "stepped before its reset");
  }
  Drain();
  CheckHeartbeats();
  HandleFailures();
  Scatter(Op::kStep, env_ids, {}, {}, mode, actions, chunk);
}

PoolBatch Pool::Recv() {
  const int want = std::min(options_.batch_size, in_flight_count_);
  if (want == 0) throw std::logic_error("Recv with no env in flight");
  while (static_cast<int>(done_order_.size()) < want && !error_) PumpOnce(WaitMs());
  if (error_) {
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
  std::vector<int32_t> ids(done_order_.begin(), done_order_.begin() + want);
  done_order_.erase(done_order_.begin(), done_order_.begin() + want);
  return Take(ids);
}

void Pool::set_batch_size(int batch_size) {
  if (batch_size < 0 || batch_size > options_.num_envs) {
    throw std::invalid_argument("batch_size " + std::to_string(batch_size) + " outside 0.." +
                                std::to_string(options_.num_envs));
  }
  if (in_flight_count_ > 0) throw std::logic_error("batch_size changed with envs in flight");
  options_.batch_size = batch_size == 0 ? options_.num_envs : batch_size;
}

PoolBatch Pool::Observe(const std::vector<int32_t>& env_ids) {
  CheckIds(env_ids);
  // the rows of each server, in the order asked
  std::map<int, std::vector<int>> rows_of;
  for (size_t i = 0; i < env_ids.size(); ++i) rows_of[placement_[env_ids[i]].server].push_back(i);
  PoolBatch out = EmptyBatch(kKindObserve, env_ids, spec_.obs_dim, served_hash_);
  armenv_msgs::batch_reply_t& r = out.reply;
  for (const auto& [server, rows] : rows_of) {
    std::vector<int32_t> local;
    for (int i : rows) local.push_back(placement_[env_ids[i]].env);
    const armenv_msgs::batch_reply_t part = FreeLane(server)->client->ObserveBatch(local);
    for (size_t j = 0; j < rows.size(); ++j) {
      const int i = rows[j];
      r.observation[i] = part.observation[j];
      r.step_type[i] = part.step_type[j];
      r.discount[i] = part.discount[j];
      r.episode_step[i] = part.episode_step[j];
    }
  }
  return out;
}

armenv_msgs::image_reply_t Pool::Image(int32_t env_id) {
  CheckIds({env_id});
  const Placement& p = placement_[env_id];
  return FreeLane(p.server)->client->Image(p.env);
}

armenv_msgs::status_reply_t Pool::ServerStatus(int server) {
  if (server < 0 || server >= static_cast<int>(servers_.size())) {
    throw std::invalid_argument("no pool server " + std::to_string(server));
  }
  if (!servers_[server].alive) {
    throw std::invalid_argument("pool server '" + servers_[server].name +
                                "' was dropped: " + servers_[server].lost_reason);
  }
  return FreeLane(server)->client->Status();
}

int64_t Pool::retries(int server) const {
  int64_t n = servers_[server].retries;
  if (servers_[server].alive) {
    for (const Lane& lane : slots_[server]->lanes) n += lane.client->stats().retries;
  }
  return n;
}

}  // namespace armenv::net
