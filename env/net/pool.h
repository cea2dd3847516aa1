// One pool of envs over every server of an LCM bus (docs/protocol.md, "Pool over many servers").
//
// Placement: the pool's envs 0..N-1 are spread over the servers in proportion to the capacity
// each announces (announce_t.num_envs, the envs it hosts; the spec's num_envs for a server named
// but not heard), in contiguous blocks in server order, each server's block on its env ids
// 0..count-1. Every server must serve the same env (the spec without its name, incarnation, env
// count and request limit).
// Scatter/gather: a pool request is split per server, and per server into requests of at most
// max_envs_per_request envs (and at most batch_size in asynchronous use); every part goes out at
// once on a client of its own (a "lane": one request in flight per client id, as exactly-once
// needs), and the replies are gathered in the order of the pool's env ids. No server waits for
// another.
// Seeds: ResetAll(seed) gives pool env k the seed PoolEnvSeed(seed, k) = seed + k (the rule of
// sim::DeriveEnvSeed), whatever server runs it, so the same seed gives the same episodes over one,
// two or three servers.
// Asynchronous stepping (EnvPool's send/recv): Send(env_ids, actions) and Recv() returning
// batch_size envs whichever finished first; per-env results are those of synchronous stepping.
// Failover: a server whose heartbeat stops (heard once, then silent for heartbeat_timeout_s), whose
// request exhausts its retries, or that answers as another incarnation (it restarted) is dropped:
// its envs' episodes end in that call as truncated (step type LAST, reward 0, the last observation
// the pool saw) with the reason in `lost`, and they are placed on live servers with room and
// reset there (seed MovedEnvSeed(seed, k, moves)); their next step returns that reset's
// observation (step type FIRST) without acting, as the server's autoreset does. A restarted
// server's new incarnation (a heartbeat under the name with another incarnation id) joins as a
// new, empty server. Nothing is resent to a surviving server: its steps stay exactly once.
#pragma once

#include <armenv_msgs/batch_reply_t.hpp>
#include <armenv_msgs/image_reply_t.hpp>
#include <armenv_msgs/spec_reply_t.hpp>

#include <cstdint>
#include <deque>
#include <exception>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "env/net/client.h"
#include "env/net/transport.h"

namespace armenv::net {

struct PoolOptions {
  int num_envs = 1;                  // envs of the pool, ids 0..num_envs-1
  std::vector<std::string> servers;  // server names; empty = every server heard in discover_ms
  int discover_ms = 2000;            // how long to listen on ARMENV_ANNOUNCE (names: for each)
  int timeout_ms = 100;              // per attempt, as ClientOptions
  int max_attempts = 50;             // sends per request, as ClientOptions
  AuthKey auth{};
  // a server heard announcing and then silent this long is dropped (0 = never by heartbeat)
  double heartbeat_timeout_s = 3.0;
  // asynchronous use: Recv returns this many envs, and sends are split into requests of at most
  // this many envs so that part of the pool finishes first (0 = num_envs)
  int batch_size = 0;
};

// where a pool env runs
struct Placement {
  int server = -1;   // index into Pool::servers()
  int32_t env = -1;  // the server's env id
  int moves = 0;     // times the env was moved off a lost server
};

// what the pool knows of one server (one incarnation)
struct PoolServer {
  std::string name;
  int64_t incarnation_id = 0;
  int capacity = 0;  // envs it hosts (announced)
  bool alive = true;
  std::string lost_reason;  // why it was dropped
  int envs = 0;             // pool envs placed on it now
  // the pool's own counts of what the server acted on (OK replies)
  int64_t requests = 0;
  int64_t env_steps = 0;
  int64_t env_resets = 0;
  double round_trip_s = 0;  // sum over requests, first send to reply
  int64_t retries = 0;      // resends over its lanes
};

// one batch: the reply's rows in the order of the pool env ids asked for (reply.env_ids are
// pool env ids), and per row "" or why the env's episode was cut (its server was lost)
struct PoolBatch {
  armenv_msgs::batch_reply_t reply;
  std::vector<std::string> lost;
};

// (seed, pool env k) => its seed: seed + k (sim::DeriveEnvSeed)
inline uint64_t PoolEnvSeed(uint64_t seed, uint64_t k) { return seed + k; }
// (seed, pool env k, moves >= 1) => the seed of its reset after its moves-th move (SplitMix64 of
// the three, so no other env's seed is taken)
uint64_t MovedEnvSeed(uint64_t seed, uint64_t k, int moves);
// (spec) => the hash of the env it serves: its document's (the spec without server name,
// incarnation, env count and request limit)
int64_t ServedEnvHash(const ServedSpec& spec);
// (two specs) => "" when they serve one env, else what differs (DescribeSpecDifferences of their
// documents, e.g. "task: reach vs none")
std::string ServedEnvDifferences(const ServedSpec& a, const ServedSpec& b);

class Pool {
 public:
  // Discovers or waits for the servers, fetches their specs, checks that they serve one env and
  // have room for num_envs, places the envs. Throws std::invalid_argument (bad options, too few
  // env slots, different envs), std::runtime_error (no server heard), and the client's errors.
  Pool(Transport* transport, PoolOptions options);
  ~Pool();
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;

  // the served env's spec (the first server's, num_envs = the pool's)
  const ServedSpec& spec() const { return spec_; }
  int num_envs() const { return options_.num_envs; }
  const std::vector<PoolServer>& servers() const { return servers_; }
  const std::vector<Placement>& placement() const { return placement_; }

  // (seed) => every env reset, env k with PoolEnvSeed(seed, k)
  PoolBatch ResetAll(uint64_t seed);
  // (pool env ids, one seed per env or none, options) => those envs reset
  PoolBatch Reset(const std::vector<int32_t>& env_ids, const std::vector<int64_t>& seeds = {},
                  const ResetOptionValues& options = {});
  // (mode, actions (num_envs x action_dim)) => every env stepped once
  PoolBatch Step(int8_t mode, const std::vector<std::vector<double>>& actions);
  // (pool env ids, mode, actions (n x action_dim)) => those envs stepped once
  PoolBatch Step(const std::vector<int32_t>& env_ids, int8_t mode,
                 const std::vector<std::vector<double>>& actions);

  // Step and Send check what every server would refuse (env ids in range, distinct and reset
  // before, a mode the spec offers, action_dim finite values each) and throw
  // std::invalid_argument before anything is sent. Another error status from a server (one the
  // pool cannot foresee) throws RequestError after the gather; that server's envs did not act,
  // the other servers' envs did and their results are dropped.
  // Asynchronous: (pool env ids not in flight, mode, actions (n x action_dim)) => their steps in
  // flight. Throws std::invalid_argument also for an env already in flight.
  void Send(const std::vector<int32_t>& env_ids, int8_t mode,
            const std::vector<std::vector<double>>& actions);
  // () => the results of batch_size envs (fewer when fewer are in flight), those that finished
  // first, in the order they finished
  PoolBatch Recv();
  // envs sent and not yet received
  int in_flight() const { return in_flight_count_; }
  // (envs per Recv, 1..num_envs; 0 = num_envs) => Recv's size and Send's request split from
  // now on. Throws std::invalid_argument outside that range, std::logic_error with envs in
  // flight.
  void set_batch_size(int batch_size);
  int batch_size() const { return options_.batch_size; }
  // (seed) => the seed MovedEnvSeed derives the resets of moved envs from, as ResetAll(seed)
  // sets it (for a caller that resets with its own per-env seeds, e.g. seed + k)
  void set_seed(uint64_t seed) { seed_ = seed; }
  uint64_t seed() const { return seed_; }

  // (pool env ids, none in flight) => their observations now, nothing stepped: one observe
  // request per server (split by its max_envs_per_request) on an idle lane, rows in the order
  // asked, lost all "". Throws as Client::ObserveBatch; no failover (nothing acted).
  PoolBatch Observe(const std::vector<int32_t>& env_ids);
  // (pool env id) => its camera image now (Client::Image on the server running it)
  armenv_msgs::image_reply_t Image(int32_t env_id);

  // (server index) => its status counters (a status request; throws as Client::Status)
  armenv_msgs::status_reply_t ServerStatus(int server);

  // () => resends over the server's lanes so far
  int64_t retries(int server) const;

 private:
  enum class Op { kReset, kStep };
  struct Lane {
    std::unique_ptr<Client> client;
    std::vector<int32_t> pool_ids;  // the pool envs of the request in flight, in its order
    Op op = Op::kStep;
  };
  struct Slot;  // one server incarnation's lanes and heartbeat
  // one env's finished result, waiting to be returned
  struct Row {
    std::vector<double> obs;  // (obs_dim)
    double reward = 0;
    int8_t terminated = 0;
    int8_t truncated = 0;
    int8_t diverged = 0;
    int8_t step_type = 0;
    double discount = 1;
    int32_t episode_step = 0;
    int8_t action_clipped = 0;
    int8_t success = 0;
    std::string lost;  // why the episode was cut ("" = a server's result)
  };

  // the options' names or discovery => servers_ and slots_
  void FindServers();
  // (name, announced capacity or 0, announced incarnation or 0) => one more server (its spec
  // fetched and checked against the pool's)
  void AddServer(const std::string& name, int capacity, int64_t incarnation);
  // (pool ids without a server) => placed on live servers with room, by capacity
  void Place(const std::vector<int32_t>& pool_ids);
  // (op, pool ids, seeds, options or mode and actions, envs per request) => requests started
  void Scatter(Op op, const std::vector<int32_t>& pool_ids, const std::vector<int64_t>& seeds,
               const ResetOptionValues& options, int8_t mode,
               const std::vector<std::vector<double>>& actions, int chunk);
  void Send(const std::vector<int32_t>& env_ids, int8_t mode,
            const std::vector<std::vector<double>>& actions, int chunk);
  // (wait, ms) => the transport pumped once, finished lanes collected, failures handled
  void PumpOnce(int wait_ms);
  // the longest wait before a lane's resend is due
  int WaitMs() const;
  // (server, op, its reply, the pool ids of its rows, queue) => rows into done_ (or queued_)
  void Collect(int server, Op op, const armenv_msgs::batch_reply_t& r,
               const std::vector<int32_t>& ids, bool queue);
  // failed_ servers dropped, their envs moved and reset
  void HandleFailures();
  // (server, reason) => dead, its in-flight envs cut, its envs appended to *to_move
  void MarkDead(int server, const std::string& reason, std::vector<int32_t>* to_move);
  // (pool env, reason) => its cut episode: truncated, LAST, reward 0, last observation
  Row CutRow(int32_t k, const std::string& reason) const;
  // (moved pool envs, placed) => reset on their new servers, FIRST rows queued (or answering a
  // lost reset)
  void ResetMoved(const std::vector<int32_t>& pool_ids);
  // (pool ids) => their done_ rows as one batch, no longer in flight
  PoolBatch Take(const std::vector<int32_t>& pool_ids);
  // (pool ids) => pumped until each has a row, then Take
  PoolBatch Gather(const std::vector<int32_t>& pool_ids);
  // ids in range, distinct, not in flight
  void CheckIds(const std::vector<int32_t>& ids) const;
  // (server) => an idle lane, a new one when all are busy
  Lane* FreeLane(int server);
  void OnAnnounce(const uint8_t* data, int size);
  // restarted servers and silent heartbeats => failed_
  void CheckHeartbeats();
  // the transport's queued messages handled (a bounded number), without waiting
  void Drain();

  Transport* transport_;
  PoolOptions options_;
  ServedSpec spec_;
  int64_t served_hash_ = 0;
  std::vector<PoolServer> servers_;
  std::vector<std::unique_ptr<Slot>> slots_;  // one per servers_ entry
  std::vector<Placement> placement_;          // (num_envs)
  int announce_token_ = -1;
  uint64_t seed_ = 0;  // of the last ResetAll
  // per pool env (num_envs): last observation, in flight, rows to return before acting again
  // (a moved env's cut episode and its new episode's start), a lost reset to answer
  std::vector<std::vector<double>> last_obs_;
  std::vector<char> in_flight_;
  std::vector<std::deque<Row>> queued_;
  std::vector<char> answer_with_reset_;
  std::vector<char> was_reset_;
  int in_flight_count_ = 0;
  // finished rows not yet returned, by pool env id, and the order they finished in (Recv)
  std::map<int32_t, Row> done_;
  std::deque<int32_t> done_order_;
  // servers heard announcing that are not in the pool: name => (incarnation, capacity)
  std::map<std::string, std::pair<int64_t, int>> heard_;
  std::vector<int> restarted_;                        // pool servers heard under a new incarnation
  std::deque<std::pair<int, std::string>> failed_;    // (server, reason) to drop
  std::vector<std::pair<int, int32_t>> lost_unsent_;  // (server, pool env) never sent
  bool handling_failures_ = false;
  std::exception_ptr error_;  // a request's own error, rethrown by Gather / Recv
};

}  // namespace armenv::net
