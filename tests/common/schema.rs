//! A small JSON Schema (2020-12 subset used by `openapi/openapi.json`) checker: `$ref` to
//! `#/components/schemas/*`, `type` (string or list), `properties`, `required`,
//! `additionalProperties` (bool or schema), `items`, `enum`, `const`, `oneOf`/`anyOf`/`allOf`,
//! `minimum`/`maximum`, `exclusiveMinimum`/`exclusiveMaximum`, `minItems`/`maxItems`. Unknown keywords are ignored.

use serde_json::Value;

fn type_ok(value: &Value, ty: &str) -> bool {
    match ty {
        "null" => value.is_null(),
        "boolean" => value.is_boolean(),
        "object" => value.is_object(),
        "array" => value.is_array(),
        "string" => value.is_string(),
        "number" => value.is_number(),
        "integer" => value.as_i64().is_some() || value.as_u64().is_some(),
        _ => false,
    }
}

/// Check `value` against `schema`; `root` is the OpenAPI document (for `$ref`).
pub fn validate(value: &Value, schema: &Value, root: &Value, path: &str) -> Result<(), String> {
    let Some(s) = schema.as_object() else {
        return if schema == &Value::Bool(false) {
            Err(format!("{path}: not allowed"))
        } else {
            Ok(())
        };
    };
    if let Some(r) = s.get("$ref").and_then(Value::as_str) {
        let pointer = r
            .strip_prefix('#')
            .ok_or_else(|| format!("external $ref {r}"))?;
        let target = root
            .pointer(pointer)
            .ok_or_else(|| format!("{path}: dangling $ref {r}"))?;
        validate(value, target, root, path)?;
    }
    if let Some(ty) = s.get("type") {
        let types: Vec<&str> = match ty {
            Value::String(t) => vec![t.as_str()],
            Value::Array(ts) => ts.iter().filter_map(Value::as_str).collect(),
            _ => vec![],
        };
        if !types.iter().any(|t| type_ok(value, t)) {
            return Err(format!("{path}: {value} is not of type {ty}"));
        }
    }
    if let Some(options) = s.get("enum").and_then(Value::as_array)
        && !options.contains(value)
    {
        return Err(format!("{path}: {value} not in enum {options:?}"));
    }
    if let Some(c) = s.get("const")
        && c != value
    {
        return Err(format!("{path}: {value} is not {c}"));
    }
    if let Some(n) = value.as_f64() {
        if let Some(min) = s.get("minimum").and_then(Value::as_f64)
            && n < min
        {
            return Err(format!("{path}: {n} < minimum {min}"));
        }
        if let Some(max) = s.get("maximum").and_then(Value::as_f64)
            && n > max
        {
            return Err(format!("{path}: {n} > maximum {max}"));
        }
        if let Some(min) = s.get("exclusiveMinimum").and_then(Value::as_f64)
            && n <= min
        {
            return Err(format!("{path}: {n} <= exclusiveMinimum {min}"));
        }
        if let Some(max) = s.get("exclusiveMaximum").and_then(Value::as_f64)
            && n >= max
        {
            return Err(format!("{path}: {n} >= exclusiveMaximum {max}"));
        }
    }
    for key in ["allOf", "anyOf", "oneOf"] {
        let Some(list) = s.get(key).and_then(Value::as_array) else {
            continue;
        };
        let passed: Vec<Result<(), String>> = list
            .iter()
            .map(|sub| validate(value, sub, root, path))
            .collect();
        let ok = passed.iter().filter(|r| r.is_ok()).count();
        let fine = match key {
            "allOf" => ok == list.len(),
            "anyOf" => ok >= 1,
            _ => ok == 1,
        };
        if !fine {
            return Err(format!("{path}: {key} failed: {passed:?}"));
        }
    }
    if let Some(obj) = value.as_object() {
        let props = s.get("properties").and_then(Value::as_object);
        if let Some(required) = s.get("required").and_then(Value::as_array) {
            for r in required.iter().filter_map(Value::as_str) {
                if !obj.contains_key(r) {
                    return Err(format!("{path}: missing required property {r}"));
                }
            }
        }
        for (k, v) in obj {
            let sub = format!("{path}.{k}");
            match props.and_then(|p| p.get(k)) {
                Some(ps) => validate(v, ps, root, &sub)?,
                None => match s.get("additionalProperties") {
                    Some(Value::Bool(false)) => {
                        return Err(format!("{path}: unexpected property {k}"));
                    }
                    Some(extra @ Value::Object(_)) => validate(v, extra, root, &sub)?,
                    _ => {}
                },
            }
        }
    }
    if let Some(items) = value.as_array() {
        if let Some(min) = s.get("minItems").and_then(Value::as_u64)
            && (items.len() as u64) < min
        {
            return Err(format!("{path}: fewer than {min} items"));
        }
        if let Some(max) = s.get("maxItems").and_then(Value::as_u64)
            && (items.len() as u64) > max
        {
            return Err(format!("{path}: more than {max} items"));
        }
        if let Some(item_schema) = s.get("items") {
            for (i, item) in items.iter().enumerate() {
                validate(item, item_schema, root, &format!("{path}[{i}]"))?;
            }
        }
    }
    Ok(())
}
