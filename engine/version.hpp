#pragma once
namespace silo {
inline constexpr const char* kSiloVersion = "0.1.0";
}
