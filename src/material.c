#include "haze/material.h"

#include <string.h>

int haze_model_parse(const char *name)
{
    for (int m = HAZE_MODEL_ABSORPTION; m <= HAZE_MODEL_TRANSFER_FUNCTION; ++m)
        if (name != NULL && strcmp(name, haze_model_name((haze_model)m)) == 0)
            return m;
    return -1;
}

const char *haze_model_name(haze_model m)
{
    switch (m) {
    case HAZE_MODEL_ABSORPTION:
        return "absorption";
    case HAZE_MODEL_EMISSION_ABSORPTION:
        return "emission_absorption";
    case HAZE_MODEL_SINGLE_SCATTER:
        return "single_scatter";
    case HAZE_MODEL_TRANSFER_FUNCTION:
        return "transfer_function";
    }
    return "unknown";
}

bool haze_model_emits(haze_model m)
{
    return m == HAZE_MODEL_EMISSION_ABSORPTION || m == HAZE_MODEL_SINGLE_SCATTER;
}
