// The `safety:` section of pointactd's and pointact-arm's config files: one reader, so both sides of the
// action chunk spell and check the envelope the same way (keys documented in pointactd.yaml).
#pragma once

#include "pointact/config/yaml_reader.h"
#include "pointact/safety/envelope.h"

namespace pointact::safety {

/// Reads the envelope keys present in `m` over the defaults in *e; throws config::YamlError naming the
/// field on a bad value. Does not call m.finish() (the section may hold other keys).
void read_envelope(config::MapReader& m, Envelope* e);

}  // namespace pointact::safety
