-- wrk: POST the JSON body in the file named by $BODY to the URL given on
-- the command line, and count the answers that are not 200.
local file = assert(io.open(os.getenv("BODY"), "rb"))
wrk.method = "POST"
wrk.body = file:read("*a")
file:close()
wrk.headers["Content-Type"] = "application/json"
