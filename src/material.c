#include "haze/material.h"
#include "enum_names.h"

#include <string.h>

static const char *const model_names[] = {"absorption", "emission_absorption", "single_scatter",
                                          "transfer_function"};

int haze_model_parse(const char *name)
{
    return haze_enum_parse(model_names, HAZE_ENUM_COUNT(model_names), name);
}

const char *haze_model_name(haze_model v)
{
    return haze_enum_name(model_names, HAZE_ENUM_COUNT(model_names), (int)v);
}

bool haze_model_emits(haze_model m)
{
    return m == HAZE_MODEL_EMISSION_ABSORPTION || m == HAZE_MODEL_SINGLE_SCATTER;
}
