// OpenAPI 3.0 document generated from the route table and the parameter table, so that the
// document cannot drift from what the server routes and validates.
// The schemas are in openapi_schemas*.cpp (openapi_schemas.hpp).
#include <regex>

#include "api.hpp"
#include "openapi_schemas.hpp"

namespace quadlab {

using openapi::Ref;

Json BuildOpenApi(const std::vector<Route>& routes, const std::string& version) {
  Json paths = Json::object();
  static const std::regex param_re(R"(\{([A-Za-z_]+)\})");
  for (const auto& r : routes) {
    Json op = Json::object();
    op["operationId"] = r.operation_id;
    op["summary"] = r.summary;
    Json params = Json::array();
    for (auto it = std::sregex_iterator(r.path.begin(), r.path.end(), param_re);
         it != std::sregex_iterator(); ++it) {
      params.push_back(Json{{"name", (*it)[1].str()},
                            {"in", "path"},
                            {"required", true},
                            {"schema", {{"type", "string"}}}});
    }
    for (const auto& q : r.query) {
      Json schema = q == "format" ? Json{{"type", "string"}, {"enum", {"json", "csv"}}}
                                  : Json{{"type", "number"}};
      params.push_back(Json{{"name", q}, {"in", "query"}, {"required", false}, {"schema", schema}});
    }
    if (!params.empty()) op["parameters"] = std::move(params);
    if (r.batch)
      op["description"] =
          "At most two batch runs at once (503 limit_reached). A run still computing after 1 s "
          "is answered 200 with a chunked JSON body that starts with spaces (one every 250 ms "
          "while it runs; JSON allows white space before the value): a client that went away "
          "makes such a write fail and its run is cancelled, its slot free at once. A "
          "half-closed client (it sent its whole request) is answered. A CSV answer sends its "
          "first line (the column names) a byte at a time instead: the same bytes as an "
          "unpadded answer. Shutdown cancels every run.";
    if (!r.request_schema.empty()) {
      op["requestBody"] = {
          {"required", r.request_schema != "SessionSpec" && r.request_schema != "SimulateSpec"},
          {"content", {{"application/json", {{"schema", Ref(r.request_schema)}}}}}};
    }
    Json content = Json::object();
    Json schema = r.response_schema.empty() ? Json{{"type", "object"}} : Ref(r.response_schema);
    if (r.content_type == "application/json") {
      content["application/json"] = {{"schema", schema}};
      if (r.response_schema == "Series" || r.response_schema == "SimulateResult")
        content["text/csv"] = {{"schema", {{"type", "string"}}}};
    } else {
      content[r.content_type] = {{"schema", {{"type", "string"}}}};
    }
    op["responses"] = {
        {std::to_string(r.success), {{"description", r.summary}, {"content", content}}},
        {"default",
         {{"description", "error"},
          {"content", {{"application/json", {{"schema", Ref("Error")}}}}}}}};
    // Access control (issue 20, docs/security.md): the role each route needs.
    const Json error_body = {{"application/json", {{"schema", Ref("Error")}}}};
    op["x-quadlab-role"] = std::string(RoleName(r.role));
    if (r.role == Role::kNone) {
      op["security"] = Json::array(
          {Json::object(), Json{{"bearer", Json::array()}}, Json{{"cookie", Json::array()}}});
    } else {
      op["responses"]["401"] = {
          {"description",
           "no token or a wrong one (when the server needs a token: always beyond loopback)"},
          {"content", error_body}};
      op["responses"]["429"] = {
          {"description",
           "too many wrong tokens from this address; the Retry-After header says when to retry"},
          {"content", error_body}};
      if (r.role == Role::kOperator)
        op["responses"]["403"] = {
            {"description",
             "forbidden_role: the viewer token may not do this; or forbidden_origin: a request "
             "from another web site"},
            {"content", error_body}};
    }
    if (r.operation_id == "dashboard")
      op["responses"]["303"] = {
          {"description",
           "GET /?token=TOKEN: a valid token is set as the HttpOnly SameSite=Strict cookie "
           "quadlab-token-PORT and the browser is sent to / without it in the address bar"}};
    std::string method = r.method;
    for (auto& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    paths[r.path][method] = std::move(op);
  }
  return Json{
      {"openapi", "3.0.3"},
      {"info",
       {{"title", "QuadLab API"},
        {"version", version},
        {"description",
         "Real-time quadrotor control lab: PID/ADRC (and SMC, PID, LADRC) sessions, "
         "Server-Sent Events, batch runs. SI units, radians. See docs/api.md."}}},
      {"servers", Json::array({Json{{"url", "http://127.0.0.1:8080"}}})},
      {"paths", std::move(paths)},
      // Operator or viewer token; needed beyond loopback, optional on it (--token).
      {"security", Json::array({Json{{"bearer", Json::array()}}, Json{{"cookie", Json::array()}}})},
      {"components",
       {{"schemas", openapi::Schemas()},
        {"securitySchemes",
         {{"bearer",
           {{"type", "http"},
            {"scheme", "bearer"},
            {"description",
             "Authorization: Bearer TOKEN (the operator or the viewer token printed at "
             "start-up)"}}},
          {"cookie",
           {{"type", "apiKey"},
            {"in", "cookie"},
            {"name", "quadlab-token-PORT"},
            {"description",
             "set by GET /?token=TOKEN; PORT is the server's port (browsers share "
             "cookies between ports)"}}}}}}}};
}

}  // namespace quadlab
