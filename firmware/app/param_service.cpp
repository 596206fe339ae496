#include "app/param_service.hpp"

#include "params/table_hash.hpp"

namespace hddservo::app {
namespace {
using params::ParamStatus;
using protocol::ParamCommand;

std::uint32_t chunk(std::string_view text, std::uint8_t k) {
  std::uint32_t v = 0;
  for (std::uint8_t i = 0; i < 4; ++i) {
    const std::size_t at = std::size_t{k} * 4u + i;
    const auto c = at < text.size() ? static_cast<std::uint8_t>(text[at]) : std::uint8_t{0};
    v |= static_cast<std::uint32_t>(c) << (8u * i);
  }
  return v;
}
}  // namespace

params::SetCheck ParamService::check_not_rescaling(const params::ParamSet& active, const params::ParamSet& set) {
  if (active.get<params::ParamId::controller>() == 0) return params::SetCheck{};
  for (std::size_t i = 0; i < params::kParamCount; ++i) {
    if ((params::kParamTable[i].flags & params::kFlagStopToChange) && set.raw[i] != active.raw[i]) {
      return params::SetCheck{ParamStatus::wrong_state, i};
    }
  }
  return params::SetCheck{};
}

protocol::ParamResponse ParamService::handle(const protocol::ParamRequest& q, std::uint64_t now_ms) {
  protocol::ParamResponse r{static_cast<std::uint8_t>(static_cast<std::uint8_t>(q.command) | protocol::kResponseFlag),
                            q.seq, ParamStatus::ok, q.arg0, 0};
  switch (q.command) {
    case ParamCommand::get_info:
      r.arg = static_cast<std::uint8_t>(params::kParamCount);
      r.data = loop_.generation();
      break;
    case ParamCommand::describe: {
      if (q.arg0 >= params::kParamCount) {
        r.status = ParamStatus::unknown_id;
        break;
      }
      const params::ParamInfo& p = params::kParamTable[q.arg0];
      if (q.arg1 == protocol::kDescribeHeader) {
        r.data = static_cast<std::uint32_t>(p.id) |
                 (static_cast<std::uint32_t>(static_cast<std::uint8_t>(p.frac_bits)) << 8) |
                 (static_cast<std::uint32_t>(p.flags) << 16) | (static_cast<std::uint32_t>(p.name.size()) << 24);
      } else if (q.arg1 == protocol::kDescribeMin) {
        r.data = static_cast<std::uint32_t>(p.min_raw);
      } else if (q.arg1 == protocol::kDescribeMax) {
        r.data = static_cast<std::uint32_t>(p.max_raw);
      } else if (q.arg1 == protocol::kDescribeDefault) {
        r.data = static_cast<std::uint32_t>(p.default_raw);
      } else if (q.arg1 >= protocol::kDescribeNameChunk &&
                 q.arg1 < protocol::kDescribeNameChunk + protocol::kMaxNameChunks) {
        r.data = chunk(p.name, static_cast<std::uint8_t>(q.arg1 - protocol::kDescribeNameChunk));
      } else if (q.arg1 >= protocol::kDescribeUnitChunk &&
                 q.arg1 < protocol::kDescribeUnitChunk + protocol::kMaxNameChunks) {
        r.data = chunk(p.unit, static_cast<std::uint8_t>(q.arg1 - protocol::kDescribeUnitChunk));
      } else {
        r.status = ParamStatus::malformed;
      }
      break;
    }
    case ParamCommand::read: {
      const auto i = params::index_of_raw_id(q.arg0);
      if (!i) {
        r.status = ParamStatus::unknown_id;
      } else if (q.arg1 > 1) {
        r.status = ParamStatus::malformed;
      } else {
        r.data = static_cast<std::uint32_t>(q.arg1 == 0 ? loop_.params().raw[*i] : staged().raw[*i]);
      }
      break;
    }
    case ParamCommand::write: {
      // The lock first: a locked drive answers `locked` before anything else (docs/security.md).
      if ((r.status = authorize(now_ms)) != ParamStatus::ok) break;
      const auto i = params::index_of_raw_id(q.arg0);
      if (!i) {
        r.status = ParamStatus::unknown_id;
        break;
      }
      if ((r.status = params::check_range(*i, q.value)) != ParamStatus::ok) break;
      const bool running = loop_.params().get<params::ParamId::controller>() != 0;
      if ((params::kParamTable[*i].flags & params::kFlagStopToChange) && running && q.value != loop_.params().raw[*i]) {
        r.status = ParamStatus::wrong_state;
        break;
      }
      if (!dirty_) staged_ = loop_.params();
      staged_.raw[*i] = q.value;
      dirty_ = true;
      r.data = static_cast<std::uint32_t>(q.value);
      break;
    }
    case ParamCommand::commit: {
      if ((r.status = authorize(now_ms)) != ParamStatus::ok) break;
      const params::ParamSet before = loop_.params();
      if (loop_.commit_pending()) {  // the last commit has not reached a sample boundary yet (no samples?)
        r.status = ParamStatus::wrong_state;
        r.arg = 0;
        r.data = loop_.generation();
        break;
      }
      params::SetCheck check = check_not_rescaling(before, staged());
      if (check.ok()) check = loop_.stage(staged());
      r.status = check.status;
      if (check.ok()) {
        previous_ = before;
        have_previous_ = true;
        dirty_ = false;
        r.data = loop_.generation() + 1;  // the generation the next sample runs with
        r.arg = 0;
      } else {
        r.arg = static_cast<std::uint8_t>(
            params::kParamTable[check.bad_index < params::kParamCount ? check.bad_index : 0].id);
        r.data = loop_.generation();
      }
      break;
    }
    case ParamCommand::rollback: {
      r.arg = 0;
      if ((r.status = authorize(now_ms)) != ParamStatus::ok) break;
      if (!have_previous_) {
        r.status = ParamStatus::wrong_state;
        break;
      }
      const params::ParamSet before = loop_.params();
      r.status = loop_.stage(previous_).status;
      if (r.status == ParamStatus::ok) {
        dirty_ = false;
        previous_ = before;
        r.data = loop_.generation() + 1;
      }
      break;
    }
    case ParamCommand::discard:
      // Gated like the writes: dropping what a tuning host staged changes the drive's state.
      r.arg = 0;
      r.data = loop_.generation();
      if ((r.status = authorize(now_ms)) != ParamStatus::ok) break;
      dirty_ = false;
      break;
    case ParamCommand::state:
      if (q.arg0 == protocol::kStateGeneral) {
        std::uint8_t flags = 0;
        if (dirty_) flags |= protocol::kStateStagedChanges;
        if (loop_.commit_pending()) flags |= protocol::kStateCommitPending;
        if (lock_) flags |= protocol::kStateWriteLock;
        if (lock_ && lock_->unlocked(now_ms)) flags |= protocol::kStateUnlocked;
        if (storage_fitted_) flags |= protocol::kStateStorage;
        if (lock_ && development_key_) flags |= protocol::kStateDevelopmentKey;
        r.arg = flags;
        r.data = loop_.generation();
      } else if (q.arg0 == protocol::kStateBoot) {
        r.arg = boot_status_;
        r.data = boot_generation_;
      } else if (q.arg0 == protocol::kStateTable) {
        r.arg = static_cast<std::uint8_t>(params::kParamCount);
        r.data = params::kDescribeHash;
      } else {
        r.status = ParamStatus::malformed;
      }
      break;
    case ParamCommand::save:
    case ParamCommand::load:
      // With storage fitted, the caller routes these to app::serve_storage (param_storage.hpp):
      // a direct call on the concrete store, no virtual dispatch in this (MCU-linked) function.
      r.arg = 0;
      if ((r.status = authorize(now_ms)) != ParamStatus::ok) break;
      r.status = ParamStatus::wrong_state;
      r.arg = protocol::kNoStorage;
      break;
    case ParamCommand::defaults:
      r.arg = 0;
      if ((r.status = authorize(now_ms)) != ParamStatus::ok) break;
      stage_whole_set(params::default_params());
      r.data = loop_.generation();
      break;
    case ParamCommand::mode:
      if ((r.status = authorize(now_ms)) != ParamStatus::ok) break;
      if (q.arg0 != protocol::kModeAdaptation || q.arg1 > protocol::kAdaptationReset) {
        r.status = ParamStatus::malformed;
        break;
      }
      if (q.arg1 == protocol::kAdaptationReset) {
        loop_.request_adaptation_reset();
      } else {
        loop_.set_adaptation_enabled(q.arg1 == protocol::kAdaptationRun);
      }
      r.data = q.arg1;
      break;
  }
  return r;
}

}  // namespace hddservo::app
