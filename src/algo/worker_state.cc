#include "asyncrl/algo/worker_state.h"

#include "asyncrl/env/state_io.h"
#include "asyncrl/util/error.h"

namespace asyncrl::algo {

void WriteVector(ByteWriter& w, const nn::Vector& v) {
  w.WriteU64(static_cast<uint64_t>(v.size()));
  for (int i = 0; i < v.size(); ++i) w.WriteF32(v[i]);
}

void ReadVectorInto(ByteReader& r, nn::Vector& v, const char* what) {
  const uint64_t n = r.ReadU64();
  if (n != static_cast<uint64_t>(v.size())) r.Fail(Format(what, " has ", n, " values, this worker needs ", v.size()));
  for (int i = 0; i < v.size(); ++i) v[i] = r.ReadF32();
}

void WriteEpisodeState(ByteWriter& w, uint32_t version, const Rng& rng, const env::Env& env, const nn::Vector& obs,
                       double episode_return, int64_t episode_length) {
  w.WriteU32(version);
  env::WriteRng(w, rng);
  w.WriteBlob(env.SaveState());
  WriteVector(w, obs);
  w.WriteF64(episode_return);
  w.WriteI64(episode_length);
}

EpisodeState ReadEpisodeState(ByteReader& r, const char* algo, uint32_t version, int obs_size, uint32_t oldest) {
  const uint32_t got = r.ReadU32();
  if (oldest == 0) oldest = version;
  if (got < oldest || got > version) {
    r.Fail(oldest == version ? Format(algo, " worker state version ", got, ", expected ", version)
                             : Format(algo, " worker state version ", got, ", expected ", oldest, " to ", version));
  }
  EpisodeState s;
  s.version = got;
  s.rng = env::ReadRng(r);
  s.env_state = r.ReadBlob();
  s.obs.resize(obs_size);
  ReadVectorInto(r, s.obs, "observation");
  s.episode_return = r.ReadF64();
  s.episode_length = r.ReadI64();
  if (s.episode_length < 0) r.Fail("negative episode length");
  return s;
}

}  // namespace asyncrl::algo
